"""A subscriber that disappears (killed, no goodbye) never blocks a live take that publishes."""

from __future__ import annotations

import select
import signal
import subprocess
import sys

import pytest

from iaso.session import read_session_info
from tests.robot.procs import iaso

pytestmark = pytest.mark.slow
DOMAIN = 97
SUBSCRIBER = """
import sys, time
from robot import msgs
from robot.dds import DdsLink
reader = DdsLink(domain_id=int(sys.argv[1])).reader("position", msgs.PointStamped)
while True:
    for msg in reader.take(N=16):
        print("position", flush=True)
    time.sleep(0.01)
"""


def test_a_killed_subscriber_does_not_stop_the_take(demo, demo_rig_file, env, tmp_path):
    out = tmp_path / "take"
    record = iaso("record", "--source", str(demo / "videos" / "cam01.mp4"),
                  "--source", str(demo / "videos" / "cam02.mp4"),
                  "--calibration", str(demo_rig_file), "--out", str(out), "--no-video",
                  "--realtime", "--loop", "--duration", "6", "--publish",
                  "--domain-id", str(DOMAIN), env=env, log=tmp_path / "record.log")
    sub = subprocess.Popen([sys.executable, "-c", SUBSCRIBER, str(DOMAIN)], env=env,
                           stdout=subprocess.PIPE, text=True)
    try:
        ready, _, _ = select.select([sub.stdout], [], [], 90.0)
        assert ready and sub.stdout.readline().strip() == "position"  # it receives ...
        sub.send_signal(signal.SIGKILL)  # ... and vanishes mid-take
        sub.wait(timeout=10)
        assert record.wait(timeout=120) == 0, (tmp_path / "record.log").read_text()
    finally:
        for p in (sub, record):
            if p.poll() is None:
                p.kill()
    info = read_session_info(out)
    assert info.status == "stopped" and info.duration_s >= 5.9  # the --duration, all of it
    published = info.quality["latency_ms"]["published"]["n"]
    assert published > 0.5 * info.frames_3d  # publishing went on after the kill
