"""Fixtures of the link tests."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def toc_cache(tmp_path_factory: pytest.TempPathFactory) -> str:
    """One TOC cache for the whole run (as a user's machine would have)."""
    return str(tmp_path_factory.mktemp("toc-cache"))
