"""The desktop app's "publish to ROS 2" option sends the take's topics over DDS."""

from __future__ import annotations

import time

import pytest

from app.recording import RecordingJob
from capture.pipeline import PipelineSettings
from robot import msgs
from robot.dds import DdsLink

pytestmark = pytest.mark.slow


def test_recording_job_publishes_posture(demo, domain_id, monkeypatch, tmp_path):
    monkeypatch.setenv("ROS_DOMAIN_ID", str(domain_id))
    sub = DdsLink(domain_id=domain_id, topic_prefix="/iaso")
    reader = sub.reader("posture", msgs.String)
    job = RecordingJob([str(demo / "videos" / "cam03.mp4")], calibration=None,
                       folder=tmp_path / "take", settings=PipelineSettings(max_frames=30),
                       publish=True)
    job.start()
    got: list = []
    deadline = time.monotonic() + 120
    while (not job.done or not got) and time.monotonic() < deadline:
        got += reader.take(N=64)
        time.sleep(0.02)
    job.join(10)
    got += reader.take(N=64)
    sub.close()
    assert job.error is None and job.summary.frames_3d == 30
    labels = [m.data for m in got if isinstance(m, msgs.String)]  # not end-of-writer samples
    assert labels and set(labels) <= {"standing", "sitting", "unknown"}
