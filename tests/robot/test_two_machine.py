"""End to end on this machine, loopback only: ``iaso record --publish`` watched by the
``cyclonedds`` tool, then two ``iaso node camera`` processes and one ``iaso node fuser``
recording the same demo videos; the two sessions must agree. Finally a camera process is
killed mid-take and the fuser must finish with the other one.
"""

from __future__ import annotations

import signal

import numpy as np
import pytest

from iaso import csvio
from iaso.session import read_session_info
from tests.robot.conftest import DEMO_FRAMES
from tests.robot.procs import iaso, wait_rows

pytestmark = pytest.mark.slow


def test_an_independent_subscriber_sees_the_posture(published_record):
    _out, printed, _listing = published_record
    assert "Subscribing" in printed, printed
    data = [line for line in printed.splitlines() if line.startswith("String_(data=")]
    assert data, printed
    assert {d for d in data} <= {"String_(data='standing')", "String_(data='sitting')",
                                 "String_(data='unknown')"}


def test_topics_carry_ros2_type_names(published_record):
    _out, _printed, listing = published_record
    for topic, type_name in [("rt/iaso/posture", "std_msgs::msg::dds_::String_"),
                             ("rt/iaso/position", "geometry_msgs::msg::dds_::PointStamped_"),
                             ("rt/iaso/skeleton",
                              "visualization_msgs::msg::dds_::MarkerArray_")]:
        assert topic in listing and type_name in listing, listing


def _fused_take(demo, rig_file, env, dom: str, tmp, *camera_args: str):
    """The demo's cam01 and cam02 through two ``iaso node camera CAMERA_ARGS`` processes
    and one ``iaso node fuser`` recording into ``tmp / "take"``, run to their end (logs in
    ``tmp``); the session folder."""
    out = tmp / "take"
    fuser = iaso("node", "fuser", "--calibration", str(rig_file), "--cameras",
                 "cam01,cam02", "--out", str(out), "--no-smooth", "--until-end",
                 "--domain-id", dom, env=env, log=tmp / "fuser.log")
    cams = [iaso("node", "camera", "--source", str(demo / "videos" / f"{name}.mp4"),
                 "--name", name, *camera_args, "--wait-fuser", "30", "--domain-id", dom,
                 env=env, log=tmp / f"{name}.log") for name in ("cam01", "cam02")]
    for p, name in zip(cams, ("cam01", "cam02"), strict=True):
        assert p.wait(timeout=120) == 0, (tmp / f"{name}.log").read_text()
    assert fuser.wait(timeout=60) == 0, (tmp / "fuser.log").read_text()
    return out


@pytest.fixture(scope="module")
def fused_session(demo, demo_rig_file, domain_id, env, tmp_path_factory):
    return _fused_take(demo, demo_rig_file, env, str(domain_id + 1),
                       tmp_path_factory.mktemp("two_machine"), "--max-frames",
                       str(DEMO_FRAMES))


def test_fuser_session_matches_the_single_process_recording(published_record, fused_session):
    ref_dir = published_record[0]
    ref, got = csvio.read_pose3d(ref_dir / "pose3d.csv"), csvio.read_pose3d(
        fused_session / "pose3d.csv")
    assert len(ref) == len(got) == DEMO_FRAMES
    np.testing.assert_array_equal(got.time_s, ref.time_s)  # the same frames paired
    np.testing.assert_array_equal(np.isnan(got.points), np.isnan(ref.points))
    assert np.nanmax(np.abs(got.points - ref.points)) < 1e-3  # metres
    np.testing.assert_array_equal(got.ncams, ref.ncams)
    assert got.extra["posture"] == ref.extra["posture"]
    for cam in (0, 1):
        a = csvio.read_pose2d(ref_dir / f"pose2d_cam{cam}.csv")
        b = csvio.read_pose2d(fused_session / f"pose2d_cam{cam}.csv")
        np.testing.assert_array_equal(a.time_s, b.time_s)
        np.testing.assert_allclose(a.keypoints, b.keypoints, atol=1e-6)
    info = read_session_info(fused_session)
    assert info.status == "complete" and info.mode == "multi" and info.up_axis == "+z"
    assert [(s.name, s.kind, s.width, s.height, s.fps) for s in info.sources] == \
        [("cam01", "remote", 1080, 1920, 60.0), ("cam02", "remote", 1080, 1920, 60.0)]
    assert info.extra["robot"]["ended"] == ["cam01", "cam02"]
    assert info.extra["robot"]["silent"] == [] and info.extra["robot"]["dropped"] == {}


def test_camera_nodes_played_as_cameras_estimate_views_that_pair(demo, demo_rig_file,
                                                                   domain_id, env, tmp_path):
    """Two ``iaso node camera --realtime`` (the demo's 100 frames played as 60 fps cameras,
    each process estimating what it can) and a fuser: on their shared sample grid the nodes
    estimate frames of the same moments, so the slower node's views pair (but for the first
    ones, while each node learns its stride). Before the grid each node took its newest
    frame whenever free: 14 of 17 views unpaired here, and on two cores 19-30 positions from
    190-212 instants of a benchmark take."""
    out = _fused_take(demo, demo_rig_file, env, str(domain_id + 3), tmp_path, "--realtime")
    info = read_session_info(out)
    views = [s.frames for s in info.sources]
    assert min(views) >= 5, views  # 1.7 s of video at 3.75 Hz or more (a stride of 16)
    # the slower node's ticks are ticks of the faster one's too, so its views pair (the
    # faster one's views at ticks the slower skipped make instants of one view)
    slower = min(info.sources, key=lambda s: s.frames)
    assert slower.unpaired <= 0.3 * slower.frames, [(s.name, s.unpaired, s.frames)
                                                    for s in info.sources]
    table = csvio.read_pose3d(out / "pose3d.csv")
    assert (table.ncams.max(axis=1) == 2).sum() >= 0.7 * min(views)
    assert "grid on the media time" in (tmp_path / "cam01.log").read_text()


def test_fuser_survives_a_killed_camera(demo, demo_rig_file, domain_id, env, tmp_path):
    out = tmp_path / "take"
    dom = str(domain_id + 2)
    fuser = iaso("node", "fuser", "--calibration", str(demo_rig_file), "--cameras",
                 "cam01,cam02", "--out", str(out), "--no-smooth", "--until-end",
                 "--silence", "2", "--domain-id", dom, env=env, log=tmp_path / "fuser.log")
    cams = {name: iaso("node", "camera", "--source", str(demo / "videos" / f"{name}.mp4"),
                       "--name", name, "--max-frames", str(DEMO_FRAMES), "--wait-fuser", "30",
                       "--domain-id", dom, env=env, log=tmp_path / f"{name}.log")
            for name in ("cam01", "cam02")}
    rows = wait_rows(out / "pose3d.csv", 10, fuser)
    cams["cam02"].send_signal(signal.SIGKILL)  # a crash: no end-of-stream message
    assert cams["cam01"].wait(timeout=120) == 0
    cams["cam02"].wait(timeout=10)
    assert fuser.wait(timeout=60) == 0, (tmp_path / "fuser.log").read_text()
    info = read_session_info(out)
    assert info.status == "complete"
    assert info.extra["robot"]["silent"] == ["cam02"]
    assert info.extra["robot"]["ended"] == ["cam01"]
    table = csvio.read_pose3d(out / "pose3d.csv")
    assert rows >= 10 and len(table) > rows
    # the last instants come from cam01 alone, up to the end of its take
    assert table.time_s[-1] == pytest.approx((DEMO_FRAMES - 1) / 60, abs=1e-3)
    assert (table.ncams[-5:] <= 1).all()
    assert "camera cam02 silent" in (tmp_path / "fuser.log").read_text()
