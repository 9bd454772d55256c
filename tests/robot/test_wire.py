"""The bytes our writers put on the wire equal rosbags' ROS 2 CDR serialisation (Galactic).

Each test publishes through a real Cyclone DDS writer (the same writers `Publisher` and the
camera node use), takes the raw serialized sample from a reader on the loopback domain, and
compares it with what ``rosbags`` makes of the same message built field by field.
"""

from __future__ import annotations

import numpy as np
import pytest
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from iaso.skeleton import Landmark
from robot import convert, msgs
from robot.dds import DdsLink
from tests.robot.wire import take_raw, to_rosbags, wait_matched

UNIX_T = 1_765_540_000.123456789


@pytest.fixture(scope="module")
def typestore():
    ts = get_typestore(Stores.ROS2_GALACTIC)
    ts.register(get_types_from_msg(msgs.KEYPOINTS_MSG_FILE.read_text(), msgs.KEYPOINTS_TYPE))
    return ts


@pytest.fixture
def link(domain_id):
    with DdsLink(domain_id=domain_id, topic_prefix="/iaso_test") as lk:
        yield lk


def _points() -> np.ndarray:
    rng = np.random.default_rng(3)
    pts = rng.normal(0.0, 0.4, (33, 3)) + np.array([0.0, 0.0, 1.0])
    pts[Landmark.LEFT_WRIST] = np.nan  # missing landmarks are left out, not sent as NaN
    return pts


@pytest.fixture(scope="module")
def humble_store():
    return get_typestore(Stores.ROS2_HUMBLE)


def _round_trip(link, typestore, name: str, message) -> tuple[bytes, bytes]:
    writer = link.writer(name, type(message))
    reader = link.reader(name, type(message))
    wait_matched(writer)
    writer.write(message)
    (wire,) = take_raw(reader, 1)
    ros = bytes(typestore.serialize_cdr(to_rosbags(typestore, message),
                                        msgs.ROS_TYPES[type(message)]))
    return wire, ros


def _same_cdr(wire: bytes, ros: bytes) -> None:
    # DDS pads a serialized sample to a multiple of 4 bytes; the padding carries no data
    assert wire[:len(ros)] == ros
    assert len(wire) == (len(ros) + 3) // 4 * 4 and not wire[len(ros):].strip(b"\0")


@pytest.mark.parametrize("text", ["standing", "sitting", "", "naïve ünïcode"])
def test_string(link, typestore, text):
    wire, ros = _round_trip(link, typestore, "posture", convert.posture_message(text))
    _same_cdr(wire, ros)
    assert wire[:4] == b"\x00\x01\x00\x00"  # CDR little endian, XCDR1 as in rmw_cyclonedds


def test_point_stamped(link, typestore):
    msg = convert.position_message(_points(), UNIX_T, "qualisys_lab")
    wire, ros = _round_trip(link, typestore, "position", msg)
    _same_cdr(wire, ros)
    back = typestore.deserialize_cdr(wire[:len(ros)], "geometry_msgs/msg/PointStamped")
    # 123456717: the float64 nearest to UNIX_T, rounded to the nanosecond
    assert (back.header.stamp.sec, back.header.stamp.nanosec) == (1_765_540_000, 123456717)
    assert back.header.frame_id == "qualisys_lab"
    pts = _points()
    mid = (pts[Landmark.LEFT_HIP] + pts[Landmark.RIGHT_HIP]) / 2
    assert [back.point.x, back.point.y, back.point.z] == mid.tolist()


def test_marker_array(link, typestore):
    msg = convert.skeleton_message(_points(), UNIX_T, "qualisys_lab")
    wire, ros = _round_trip(link, typestore, "skeleton", msg)
    _same_cdr(wire, ros)
    back = typestore.deserialize_cdr(wire[:len(ros)], "visualization_msgs/msg/MarkerArray")
    joints, bones = back.markers
    assert joints.type == joints.SPHERE_LIST and bones.type == bones.LINE_LIST
    assert len(joints.points) == 32 and len(joints.colors) == 32  # the wrist is missing
    assert len(bones.points) == 2 * len(bones.colors) // 2 and len(bones.points) % 2 == 0


def test_marker_array_humble_layout(domain_id, humble_store):
    with DdsLink(domain_id=domain_id, topic_prefix="/iaso_humble") as lk:
        msg = convert.skeleton_message(_points(), UNIX_T, "qualisys_lab", distro="humble")
        wire, ros = _round_trip(lk, humble_store, "skeleton", msg)
    _same_cdr(wire, ros)
    back = humble_store.deserialize_cdr(wire[:len(ros)], "visualization_msgs/msg/MarkerArray")
    assert len(back.markers[0].points) == 32 and back.markers[1].mesh_file.filename == ""


def test_keypoints2d(link, typestore):
    kp = np.column_stack([np.linspace(0, 1079, 33), np.linspace(0, 1919, 33),
                          np.linspace(0, 1, 33)])
    kp[Landmark.NOSE] = np.nan
    world = kp[:, [1, 0, 2]] / 1000.0
    msg = convert.keypoints_message("cam01", 41, 0.6833, msgs.TIME_MEDIA, UNIX_T, 60.0,
                                    (1080, 1920), kp, world)
    wire, ros = _round_trip(link, typestore, "keypoints2d", msg)
    _same_cdr(wire, ros)
    back = typestore.deserialize_cdr(wire[:len(ros)], msgs.KEYPOINTS_TYPE)
    assert (back.width, back.height, back.frame_index) == (1080, 1920, 41)
    np.testing.assert_array_equal(back.keypoints.reshape(33, 3), kp)


def test_end_of_stream(link, typestore):
    msg = convert.end_of_stream_message("cam02", UNIX_T, msgs.TIME_WALL, 30.0, (640, 480))
    wire, ros = _round_trip(link, typestore, "keypoints2d", msg)
    _same_cdr(wire, ros)
