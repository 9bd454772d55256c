"""``iaso export rosbag`` on the demo session, read back with rosbags."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from iaso import csvio
from iaso.cli import main
from iaso.errors import InputFileError, UsageError
from iaso.skeleton import Landmark
from robot.bag import export_rosbag

pytestmark = pytest.mark.slow


def _read(bag, store=Stores.ROS2_GALACTIC):
    ts = get_typestore(store)
    out: dict[str, list] = {}
    with Reader(bag) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        for conn, t_ns, raw in reader.messages():
            out.setdefault(conn.topic, []).append((t_ns, ts.deserialize_cdr(raw, conn.msgtype)))
    return types, out


@pytest.fixture(scope="module")
def session(published_record, tmp_path_factory):
    """The recorded demo session plus a TUG phase file as the analysis writes it."""
    folder = tmp_path_factory.mktemp("bag") / "take"
    shutil.copytree(published_record[0], folder)
    t = csvio.read_pose3d(folder / "pose3d.csv").time_s
    phases = ["sitting"] * 20 + ["sit_to_stand"] * 25 + ["walk_out"] * (len(t) - 45)
    rows = [f"{i},{ti:.4f},{p}" for i, (ti, p) in enumerate(zip(t, phases, strict=True))]
    (folder / "tug_phases.csv").write_text("frame,time_s,phase\n" + "\n".join(rows) + "\n")
    return folder


def test_bag_holds_every_instant_with_its_capture_stamp(session, tmp_path):
    bag = tmp_path / "bag"
    assert main(["export", "rosbag", str(session), "--out", str(bag)]) == 0
    types, msgs = _read(bag)
    assert types == {"/iaso/posture": "std_msgs/msg/String",
                     "/iaso/posture_change": "std_msgs/msg/String",
                     "/iaso/position": "geometry_msgs/msg/PointStamped",
                     "/iaso/skeleton": "visualization_msgs/msg/MarkerArray",
                     "/iaso/tug_phase": "std_msgs/msg/String"}
    table = csvio.read_pose3d(session / "pose3d.csv")
    sec = np.floor(table.unix_time)
    stamps_ns = sec.astype(np.int64) * 1_000_000_000 + np.round(
        (table.unix_time - sec) * 1e9).astype(np.int64)
    assert len(msgs["/iaso/skeleton"]) == len(msgs["/iaso/posture"]) == len(table) == 60
    assert [t for t, _ in msgs["/iaso/skeleton"]] == stamps_ns.tolist()
    assert [m.data for _, m in msgs["/iaso/posture"]] == table.extra["posture"]
    hips_ok = np.isfinite(table.points[:, [Landmark.LEFT_HIP, Landmark.RIGHT_HIP]]).all(
        axis=(1, 2))
    positions = msgs["/iaso/position"]
    assert len(positions) == int(hips_ok.sum())
    for (t_ns, m), i in zip(positions, np.flatnonzero(hips_ok), strict=True):
        stamp_ns = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
        assert t_ns == stamp_ns == stamps_ns[i]
        mid = table.points[i, [Landmark.LEFT_HIP, Landmark.RIGHT_HIP]].mean(axis=0)
        np.testing.assert_allclose([m.point.x, m.point.y, m.point.z], mid, atol=1e-9)
        assert m.header.frame_id == "qualisys_lab"
    changes = [m.data for _, m in msgs["/iaso/posture_change"]]
    labels = table.extra["posture"]
    assert changes == [lab for k, lab in enumerate(labels) if k == 0 or labels[k - 1] != lab]
    phases = msgs["/iaso/tug_phase"]
    assert [m.data for _, m in phases] == ["sitting", "sit_to_stand", "walk_out"]
    assert [t for t, _ in phases] == [stamps_ns[0], stamps_ns[20], stamps_ns[45]]


def test_mcap_storage_with_humble_definitions(session, tmp_path):
    counts = export_rosbag(session, tmp_path / "bag", storage="mcap", distro="humble")
    _types, msgs = _read(tmp_path / "bag", Stores.ROS2_HUMBLE)
    assert {k.removeprefix("/iaso/"): len(v) for k, v in msgs.items()} == counts
    assert counts["skeleton"] == 60
    assert msgs["/iaso/skeleton"][0][1].markers[0].texture_resource == ""


def test_export_errors(session, tmp_path):
    (tmp_path / "exists").mkdir()
    with pytest.raises(UsageError, match="already exists"):
        export_rosbag(session, tmp_path / "exists")
    with pytest.raises(UsageError, match="--ros-distro must be one of galactic, humble"):
        export_rosbag(session, tmp_path / "bag", distro="rolling")
    empty = tmp_path / "empty"
    shutil.copytree(session, empty)
    (empty / "pose3d.csv").unlink()
    with pytest.raises(InputFileError, match=r"pose3d\.csv"):
        export_rosbag(empty, tmp_path / "bag")
    assert not (tmp_path / "bag").exists()
