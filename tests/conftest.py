"""Shared fixtures: the real recordings in ../shared/data and the pose2sim demo."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("GLOG_minloglevel", "2")

ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = ROOT.parent / "shared" / "data"


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """``../shared/data`` (real recordings); the test is skipped when it is absent."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"real recordings not present at {SHARED_DATA} (see shared/data/README.md)")
    return SHARED_DATA


@pytest.fixture(scope="session")
def demo() -> Path:
    """The pose2sim Demo_SinglePerson folder, fetched with pip on first use."""
    from capture.samples import SampleError, fetch_demo

    try:
        return fetch_demo()
    except SampleError as err:
        pytest.skip(f"demo data unavailable: {err}")
