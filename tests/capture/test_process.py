"""``iaso process``: every frame of the raw videos again, batch-triangulated and smoothed."""

from __future__ import annotations

import json

import numpy as np
import pytest

from iaso import csvio
from iaso.cli import main

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def processed(demo, demo_rig_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("proc") / "take"
    assert main(["record", "--source", str(demo / "videos" / "cam01.mp4"), "--source",
                 str(demo / "videos" / "cam02.mp4"), "--calibration", str(demo_rig_file),
                 "--out", str(out), "--max-frames", "60", "--no-classify"]) == 0
    before = csvio.read_pose3d(out / "pose3d.csv")
    assert main(["process", str(out)]) == 0
    return out, before


def _jerk(points):
    """Median second difference of the limb joints (m / frame^2)."""
    acc = np.diff(points[:, 11:29], n=2, axis=0)
    return float(np.nanmedian(np.linalg.norm(acc, axis=-1)))


def test_process_rewrites_the_session(processed):
    out, before = processed
    final = csvio.read_pose3d(out / "pose3d.csv")
    raw = csvio.read_pose3d(out / "pose3d_raw.csv")
    assert len(final) == len(raw) == len(before) == 60
    np.testing.assert_allclose(final.time_s, before.time_s, atol=1e-6)
    assert set(final.extra["posture"]) <= {"standing", "sitting", "unknown"}
    assert final.extra["posture"].count("standing") > 50  # the demo subject stands throughout
    assert _jerk(final.points) < 0.7 * _jerk(raw.points)
    # offline smoothing moves points by millimetres, not decimetres
    d = np.linalg.norm(final.points - raw.points, axis=-1)
    assert np.nanmedian(d) < 0.01
    info = json.loads((out / "session.json").read_text())
    assert info["quality"]["processed"]["cutoff_hz"] == 6.0
    assert info["quality"]["reprojection_px"]["limb"]["median"] < 6
    assert not (out / ".process").exists()


def test_process_without_videos_is_refused(processed, tmp_path, capsys):
    out, _ = processed
    copy = tmp_path / "copy"
    copy.mkdir()
    for name in ("session.json", "pose3d.csv"):
        (copy / name).write_bytes((out / name).read_bytes())
    assert main(["process", str(copy)]) == 2
    assert "cam0.mp4: raw video missing" in capsys.readouterr().err
