"""Fixtures of the TUG analysis tests: the shipped model, loaded explicitly."""

from __future__ import annotations

import pytest

from analysis.model import SHIPPED_MODEL, TugModel


@pytest.fixture(scope="session")
def model() -> TugModel:
    """The model shipped with the package (fitted on the 35 Kinect dev trials)."""
    return TugModel.load(SHIPPED_MODEL)
