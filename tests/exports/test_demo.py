"""The pose2sim demo's 3D (all four cameras, processed) exported and read back the same."""

from __future__ import annotations

import numpy as np
import pytest

from iaso.cli import main
from kinematics.angles import joint_angles
from tests.exports.readers import read_mot, read_trc
from tests.kinematics.sessions import write_session

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def demo_session(demo, demo_landmarks, tmp_path_factory):
    from calibration.importers import qualisys
    from triangulation.offline import process_offline

    rig = qualisys.read(demo / "calibration" / "Calib.qca.txt")
    kp, wl = demo_landmarks
    result = process_offline(rig, kp, wl, 60.0)
    folder = write_session(tmp_path_factory.mktemp("demo") / "take", result.points,
                           ncams=result.raw.ncams)
    return folder, result.points


def test_demo_exports_read_back_with_the_same_numbers(demo_session, tmp_path, capsys):
    import c3d

    folder, pts = demo_session
    for fmt in ("trc", "c3d", "mot"):
        assert main(["export", fmt, str(folder), "--out", str(tmp_path / f"d.{fmt}")]) == 0
    capsys.readouterr()
    assert np.isfinite(pts).mean() > 0.9  # the demo: a few landmarks missing near the end
    trc = read_trc(tmp_path / "d.trc")
    np.testing.assert_allclose(trc["points"], 1000 * pts[..., [1, 2, 0]], atol=0.006,
                               equal_nan=True)
    with open(tmp_path / "d.c3d", "rb") as fh:
        frames = np.stack([p.copy() for _, p, _ in c3d.Reader(fh).read_frames()])
    xyz = np.where(frames[..., 3:4] < 0, np.nan, frames[..., :3])
    np.testing.assert_allclose(xyz, 1000 * pts, atol=1e-3, equal_nan=True)
    mot = read_mot(tmp_path / "d.mot")
    np.testing.assert_allclose(mot["data"][:, 1:], joint_angles(pts, "+z"), atol=2e-3,
                               equal_nan=True)
