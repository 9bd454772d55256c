"""``iaso record`` and the robot's fuser run the same consumer: given the same views they
write the same session (the views of a real record of the demo, sent over real DDS)."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from calibration.toml_io import load_rig
from capture.fusion import match_rig
from capture.pipeline import Pipeline, PipelineSettings
from robot import convert, msgs
from robot.dds import DdsLink
from robot.fuser_node import KEYPOINTS_TOPIC, FuserNode, FuserSettings
from tests.robot.conftest import DEMO_FRAMES
from tests.robot.wire import wait_matched

pytestmark = pytest.mark.slow
CAMERAS = ("cam01", "cam02")


def _cells(path):
    return [line.split(",") for line in path.read_text().splitlines()]


def test_the_fuser_writes_the_pose3d_of_iaso_record(demo, demo_rig_file, domain_id, tmp_path):
    views: list = []
    record = tmp_path / "record"
    Pipeline([str(demo / "videos" / f"{c}.mp4") for c in CAMERAS], rig=load_rig(demo_rig_file),
             settings=PipelineSettings(max_frames=DEMO_FRAMES, write_video=False),
             folder=record, listeners=[lambda inst: views.append(inst.samples)]).run()
    rig = match_rig(load_rig(demo_rig_file), list(CAMERAS), list(CAMERAS))

    fused = tmp_path / "fuser"
    link = DdsLink(domain_id=domain_id, topic_prefix="/same")
    node = FuserNode(rig, link, FuserSettings(until_end=True), folder=fused)
    thread = threading.Thread(target=node.run)
    thread.start()
    peer = DdsLink(domain_id=domain_id, topic_prefix="/same")
    writer = peer.writer(KEYPOINTS_TOPIC, msgs.Keypoints2D, depth=256)
    wait_matched(writer)
    for samples in views:
        for cam, s in sorted(samples.items()):
            writer.write(convert.keypoints_message(CAMERAS[cam], s.index, s.time_s,
                                                   msgs.TIME_MEDIA, s.unix_time_s, 60.0,
                                                   s.size, s.keypoints, s.world))
    for cam, name in enumerate(CAMERAS):
        writer.write(convert.end_of_stream_message(name, 0.0, msgs.TIME_MEDIA, 60.0,
                                                   rig.cameras[cam].size))
    thread.join(timeout=60)
    peer.close()
    link.close()
    assert not thread.is_alive()

    want, got = _cells(record / "pose3d.csv"), _cells(fused / "pose3d.csv")
    assert len(want) == len(got) == DEMO_FRAMES + 1 and want[0] == got[0]
    unix = want[0].index("unix_time")
    for w, g in zip(want[1:], got[1:], strict=True):
        # a message stamp carries the capture time in whole nanoseconds: the same to 1 us
        assert float(g[unix]) == pytest.approx(float(w[unix]), abs=1e-6)
        assert g[:unix] + g[unix + 1:] == w[:unix] + w[unix + 1:]  # every other cell
    for cam in (0, 1):
        assert (record / f"pose2d_cam{cam}.csv").read_text() == \
            (fused / f"pose2d_cam{cam}.csv").read_text()
    posture = np.array([r[-2] for r in got[1:]])
    assert set(posture) <= {"sitting", "standing", "unknown"}
