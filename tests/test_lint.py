"""The code base is lint-clean (ruff, configured in pyproject.toml)."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def test_that_ruff_finds_nothing():
    ruff = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    if not Path(ruff).exists():
        pytest.fail("ruff is not installed: install the test extra (pip install -e '.[test]')")
    result = subprocess.run(
        [
            ruff,
            "check",
            "--quiet",
            *[p for p in ("rrtapf_flight", "tests", "tools") if (REPO / p).exists()],
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stdout + result.stderr


def test_that_the_code_is_formatted_as_ruff_format_writes_it():
    ruff = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    if not Path(ruff).exists():
        pytest.fail("ruff is not installed: install the test extra (pip install -e '.[test]')")
    paths = [p for p in ("rrtapf_flight", "tests", "tools") if (REPO / p).exists()]
    result = subprocess.run(
        [ruff, "format", "--check", "--quiet", *paths],
        cwd=REPO,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, "run: ruff format .\n" + result.stdout + result.stderr
