"""Fixtures of the flight-log tests."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from flightlog_sample import write_sample


@pytest.fixture
def sample_log(tmp_path: Path) -> tuple[Path, dict[str, list[dict[str, Any]]]]:
    path = tmp_path / "sample.mcap"
    return path, write_sample(path)
