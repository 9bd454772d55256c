"""DDS tests stay on the loopback interface and on their own domain ids."""

from __future__ import annotations

import os

import pytest

from tests.robot.wire import LOOPBACK_XML, loopback_env

pytest.importorskip("cyclonedds", reason="needs the [ros] extra (pip install -e '.[ros]')")

# Cyclone reads CYCLONEDDS_URI when the first participant is created, i.e. after this.
os.environ["CYCLONEDDS_URI"] = LOOPBACK_XML


@pytest.fixture(scope="module")
def domain_id(request) -> int:
    """A domain per test module, away from 0 (a real robot) and from each other."""
    return 100 + (sum(map(ord, request.module.__name__)) % 100)


DEMO_FRAMES = 60  # one second of the 60 fps demo per camera
PUBLISH_DOMAIN = 99


@pytest.fixture(scope="session")
def demo_rig_file(demo, tmp_path_factory):
    """The demo's Qualisys calibration imported the way users do it (``iaso calibration
    import --from qualisys``)."""
    from iaso.cli import main

    path = tmp_path_factory.mktemp("robot_cal") / "demo.toml"
    rc = main(["calibration", "import", "--from", "qualisys",
               str(demo / "calibration" / "Calib.qca.txt"), "--out", str(path)])
    assert rc == 0
    return path


@pytest.fixture(scope="session")
def env(tmp_path_factory):
    """Environment of child processes: Cyclone on the loopback interface only."""
    return loopback_env(tmp_path_factory.mktemp("dds"))


@pytest.fixture(scope="session")
def published_record(demo, demo_rig_file, env, tmp_path_factory):
    """The demo (cam01 + cam02, Qualisys calibration, no smoothing) recorded by one
    ``iaso record --publish`` process, with what ``cyclonedds subscribe`` and
    ``cyclonedds ls`` saw of it: (session folder, subscriber output, listing)."""
    from tests.robot.procs import iaso, watch

    domain_id = PUBLISH_DOMAIN
    tmp = tmp_path_factory.mktemp("published")
    out = tmp / "take"
    proc = iaso("record", "--source", str(demo / "videos" / "cam01.mp4"),
                "--source", str(demo / "videos" / "cam02.mp4"),
                "--calibration", str(demo_rig_file), "--out", str(out), "--no-video",
                "--no-smooth", "--max-frames", str(DEMO_FRAMES), "--publish",
                "--domain-id", str(domain_id), env=env, log=tmp / "record.log")
    printed, listing = watch(proc, "rt/iaso/posture", domain_id, env)
    assert proc.wait(timeout=120) == 0, (tmp / "record.log").read_text()
    return out, printed, listing
