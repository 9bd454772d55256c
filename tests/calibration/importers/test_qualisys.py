"""Qualisys: conventions proven by reprojection of the demo's landmarks; malformed files."""

from __future__ import annotations

import numpy as np
import pytest

from calibration.importers import qualisys
from iaso.errors import CalibrationError
from iaso.skeleton import LIMB_JOINTS
from triangulation.landmarks import triangulate_landmarks

LIMB = [int(j) for j in LIMB_JOINTS]


def _median_reprojection(rig, keypoints):
    res = triangulate_landmarks(rig, keypoints[:, :, LIMB], weighted=False)
    err = res.view_err_px[res.used]
    return float(np.median(err[np.isfinite(err)]))


def test_qualisys_intrinsics_and_positions(demo):
    rig = qualisys.read(demo / "calibration" / "Calib.qca.txt")
    assert rig.names == ["cam01", "cam02", "cam03", "cam04"]
    assert rig.up_axis == "+z"
    c = rig.cameras[0]
    assert c.size == (1088, 1920)
    # 1/64-pixel units: focalLengthU 107599.671875 / 64, centerPointU 34110.316406 / 64.
    assert c.matrix[0, 0] == pytest.approx(107599.671875 / 64)
    assert c.matrix[0, 2] == pytest.approx(34110.316406 / 64)
    # Positions in metres, cameras 1.7-2.1 m above the lab floor, looking at the person
    # standing near the origin (positive depth).
    np.testing.assert_allclose(c.position, [1.4602, -1.9092, 1.8965], atol=1e-4)
    for cam in rig.cameras:
        assert 1.6 < cam.position[2] < 2.2
        assert cam.depth(np.array([0.0, 0.0, 1.0])) > 2.0


@pytest.mark.slow
def test_qualisys_axis_convention_is_proven_by_reprojection(demo, demo_landmarks, monkeypatch):
    keypoints, _ = demo_landmarks
    path = demo / "calibration" / "Calib.qca.txt"
    ours = _median_reprojection(qualisys.read(path), keypoints)
    assert ours < 20.0  # naive DLT of all four views, swaps included: ~17 px
    pair = _median_reprojection(qualisys.read(path).subset([2, 3]), keypoints[2:])
    assert pair < 12.0
    for flip in ([-1.0, 1.0, -1.0], [1.0, 1.0, 1.0]):
        monkeypatch.setattr(qualisys, "_QUALISYS_TO_OPENCV", np.diag(flip))
        wrong = _median_reprojection(qualisys.read(path), keypoints)
        assert wrong > 3 * ours


def test_qualisys_errors(tmp_path):
    p = tmp_path / "c.qca.txt"
    p.write_text("<calibration><cameras></cameras></calibration>")
    with pytest.raises(CalibrationError, match="no <cameras>/<camera> elements"):
        qualisys.read(p)
    p.write_text("<calibration><cameras><camera serial='A'><fov_video left='0' top='0' "
                 "right='99' bottom='99'/></camera></cameras></calibration>")
    with pytest.raises(CalibrationError, match=r"camera A\): <intrinsic> is missing"):
        qualisys.read(p)
    p.write_text("not xml")
    with pytest.raises(CalibrationError, match="not a Qualisys XML calibration"):
        qualisys.read(p)
