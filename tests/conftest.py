"""Shared fixtures: the real data of ../shared/data (skipped with a reason when absent)."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("SEISLIQ_SHARED", REPO.parent / "shared"))
SHARED_DATA = SHARED / "data"


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """Path of ``../shared/data``; the test is skipped when the folder is absent."""
    if not SHARED_DATA.is_dir():
        pytest.skip(
            f"real test data not found at {SHARED_DATA} (a user's clone has no ../shared; "
            "set SEISLIQ_SHARED to point at it)"
        )
    return SHARED_DATA


#: what tools (not the tests) may create in the working directory
_TOOL_ENTRIES = {".hypothesis", ".pytest_cache", "__pycache__", ".ruff_cache"}


@pytest.fixture(autouse=True)
def _writes_nothing_in_the_working_directory():
    """A test writes only under its ``tmp_path`` (issue 22): a file or folder that appears in
    the directory pytest runs from (the checkout, for the README's command) fails the test."""
    cwd = Path.cwd()
    before = set(os.listdir(cwd))
    yield
    new = set(os.listdir(cwd)) - before - _TOOL_ENTRIES
    assert not new, f"the test wrote {sorted(new)} into {cwd}: write under tmp_path"
