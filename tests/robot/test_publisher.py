"""`Publisher` over real DDS: what a ROS 2 subscriber receives for one instant; never blocking."""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import pytest

from capture.fusion import Fused
from capture.latency import LatencyMeter
from capture.pipeline import Instant
from iaso.errors import UsageError
from iaso.rig import Rig
from iaso.skeleton import BONES, Landmark
from robot import convert, msgs
from robot.dds import DdsLink, check_topic_prefix, dds_topic_name, resolve_domain_id
from robot.publisher import Publisher, frame_id_for
from tests.robot.wire import wait_matched

UNIX_T = 1_765_540_123.5


def _instant(posture: str, points: np.ndarray, frame: int = 0) -> Instant:
    fused = Fused(points, np.zeros(33), np.full(33, 2))
    return Instant(frame, frame / 60, UNIX_T + frame / 60, {}, fused, posture, 0.9)


def _points() -> np.ndarray:
    pts = np.linspace([-0.3, -0.2, 0.1], [0.3, 0.2, 1.7], 33)
    pts[Landmark.NOSE] = np.nan
    return pts


def _take(reader, n: int, timeout_s: float = 5.0) -> list:
    out: list = []
    t_end = time.monotonic() + timeout_s
    while len(out) < n and time.monotonic() < t_end:
        out += reader.take(N=64)
        time.sleep(0.01)
    return out


@pytest.fixture
def pub_and_readers(domain_id):
    link = DdsLink(domain_id=domain_id, topic_prefix="/pub_test")
    pub = Publisher(link, "qualisys_lab")
    sub = DdsLink(domain_id=domain_id, topic_prefix="/pub_test")
    readers = {"posture": sub.reader("posture", msgs.String),
               "posture_change": sub.reader("posture_change", msgs.String),
               "position": sub.reader("position", msgs.PointStamped),
               "skeleton": sub.reader("skeleton", msgs.MarkerArray),
               "tug_phase": sub.reader("tug_phase", msgs.String)}
    for w in pub._w.values():
        wait_matched(w)
    yield pub, readers
    pub.close()
    sub.close()


def _sent(pub, n: int, timeout_s: float = 5.0) -> None:
    t_end = time.monotonic() + timeout_s
    while pub.stats.sent < n and time.monotonic() < t_end:
        time.sleep(0.002)


def test_one_instant_on_every_topic(pub_and_readers):
    pub, r = pub_and_readers
    pts = _points()
    for frame, posture in enumerate(["sitting", "sitting", "standing"]):
        pub.on_instant(_instant(posture, pts, frame))
        _sent(pub, frame + 1)  # instants at a frame rate the publisher keeps up with
    pub.publish_tug_phase("sit_to_stand")
    assert [m.data for m in _take(r["posture"], 3)] == ["sitting", "sitting", "standing"]
    assert [m.data for m in _take(r["posture_change"], 2)] == ["sitting", "standing"]
    assert [m.data for m in _take(r["tug_phase"], 1)] == ["sit_to_stand"]
    positions = _take(r["position"], 3)
    assert len(positions) == 3
    p = positions[0]
    assert p.header.frame_id == "qualisys_lab"
    assert (p.header.stamp.sec, p.header.stamp.nanosec) == (1_765_540_123, 500_000_000)
    mid = (pts[Landmark.LEFT_HIP] + pts[Landmark.RIGHT_HIP]) / 2
    assert [p.point.x, p.point.y, p.point.z] == pytest.approx(mid.tolist(), abs=1e-12)
    joints, bones = _take(r["skeleton"], 3)[0].markers
    assert joints.type == msgs.MARKER_SPHERE_LIST and len(joints.points) == 32
    assert bones.type == msgs.MARKER_LINE_LIST
    n_bones = sum(1 for a, b in BONES if Landmark.NOSE not in (a, b))
    assert len(bones.points) == 2 * n_bones == len(bones.colors)
    left = joints.colors[[lm for lm in Landmark if lm != Landmark.NOSE].index(Landmark.LEFT_HIP)]
    assert (left.r, left.g, left.b) == pytest.approx(convert.SIDE_COLOURS["left"][:3])


def test_a_missing_hip_publishes_no_position(pub_and_readers):
    pub, r = pub_and_readers
    pts = _points()
    pts[Landmark.RIGHT_HIP] = np.nan
    pub.on_instant(_instant("unknown", pts))
    assert len(_take(r["skeleton"], 1)) == 1
    assert _take(r["position"], 1, timeout_s=0.5) == []


def test_humble_subscribers_get_the_humble_marker_layout(domain_id):
    link = DdsLink(domain_id=domain_id, topic_prefix="/pub_humble")
    pub = Publisher(link, "w", distro="humble")
    sub = DdsLink(domain_id=domain_id, topic_prefix="/pub_humble")
    reader = sub.reader("skeleton", msgs.MarkerArrayHumble)
    wait_matched(pub._w["skeleton"])
    pub.on_instant(_instant("standing", _points()))
    (got,) = _take(reader, 1)
    assert len(got.markers[0].points) == 32 and got.markers[1].texture.format == ""
    pub.close()
    sub.close()
    with pytest.raises(UsageError, match="--ros-distro must be one of galactic, humble"):
        Publisher(DdsLink(domain_id=domain_id), "w", distro="rolling")


def test_a_topic_is_never_more_than_one_instant_behind(domain_id):
    """Instants faster than the publisher can send: an unsent one is replaced by the next
    (counted), never queued, and the newest always goes out; the published latency is
    measured for those sent."""
    link = DdsLink(domain_id=domain_id, topic_prefix="/pub_flood")
    meter = LatencyMeter()
    pub = Publisher(link, "w", latency=meter)
    sub = DdsLink(domain_id=domain_id, topic_prefix="/pub_flood")
    reader = sub.reader("position", msgs.PointStamped, depth=1)
    wait_matched(pub._w["position"])
    pts = _points()
    for frame in range(300):
        inst = _instant("standing", pts, frame)
        pub.on_instant(dataclasses.replace(inst, t_capture_s=time.monotonic()))
    pub.close()
    s = pub.stats
    assert s.submitted == 300 and s.dropped > 0 and s.sent + s.dropped == 300
    (last,) = _take(reader, 1)
    assert convert.stamp_to_unix(last.header.stamp) == pytest.approx(UNIX_T + 299 / 60)
    assert meter.summary()["published"]["n"] == s.sent
    sub.close()


def test_names_and_ids():
    assert dds_topic_name("/iaso", "posture") == "rt/iaso/posture"
    assert msgs.String.__idl_typename__ == "std_msgs::msg::dds_::String_"
    assert msgs.MarkerArray.__idl_typename__ == "visualization_msgs::msg::dds_::MarkerArray_"
    assert frame_id_for("qualisys lab") == "qualisys_lab"
    assert frame_id_for("camera cam01") == "camera_cam01"
    assert frame_id_for(None) == "mediapipe_world"
    assert frame_id_for(Rig([], world_frame="2 boards").world_frame) == "frame_2_boards"
    for bad in ("iaso", "/iaso/", "/9iaso", "/ia so"):
        with pytest.raises(UsageError, match="--topic-prefix must look like"):
            check_topic_prefix(bad)
    with pytest.raises(UsageError, match="between 0 and 232, got 300"):
        resolve_domain_id(300)


def test_domain_id_from_ros_domain_id(monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", "42")
    assert resolve_domain_id(None) == 42 and resolve_domain_id(7) == 7
    monkeypatch.setenv("ROS_DOMAIN_ID", "x")
    with pytest.raises(UsageError, match="ROS_DOMAIN_ID must be a whole number, got 'x'"):
        resolve_domain_id(None)


def test_stamps():
    assert convert.stamp(1.9999999999) == msgs.Time(2, 0)
    assert convert.stamp(-0.25) == msgs.Time(-1, 750_000_000)
    with pytest.raises(ValueError, match="finite"):
        convert.stamp(float("nan"))
