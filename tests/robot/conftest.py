"""DDS tests stay on the loopback interface and on their own domain ids."""

from __future__ import annotations

import os

import pytest

from tests.robot.wire import LOOPBACK_XML

pytest.importorskip("cyclonedds", reason="needs the [ros] extra (pip install -e '.[ros]')")

# Cyclone reads CYCLONEDDS_URI when the first participant is created, i.e. after this.
os.environ["CYCLONEDDS_URI"] = LOOPBACK_XML


@pytest.fixture
def domain_id(request) -> int:
    """A domain per test module, away from 0 (a real robot) and from each other."""
    return 100 + (sum(map(ord, request.module.__name__)) % 100)
