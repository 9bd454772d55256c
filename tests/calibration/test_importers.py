"""Importers: Qualisys conventions proven by reprojection; bodypose3d files."""

from __future__ import annotations

import numpy as np
import pytest

import calibration.importers as importers
from calibration.importers import import_bodypose3d, import_qualisys
from iaso.errors import CalibrationError
from iaso.skeleton import LIMB_JOINTS
from triangulation.landmarks import triangulate_landmarks

LIMB = [int(j) for j in LIMB_JOINTS]


def _median_reprojection(rig, keypoints):
    res = triangulate_landmarks(rig, keypoints[:, :, LIMB], weighted=False)
    err = res.view_err_px[res.used]
    return float(np.median(err[np.isfinite(err)]))


def test_qualisys_intrinsics_and_positions(demo):
    rig = import_qualisys(demo / "calibration" / "Calib.qca.txt")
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
    ours = _median_reprojection(import_qualisys(path), keypoints)
    assert ours < 20.0  # naive DLT of all four views, swaps included: ~17 px
    pair = _median_reprojection(import_qualisys(path).subset([2, 3]), keypoints[2:])
    assert pair < 12.0
    for flip in ([-1.0, 1.0, -1.0], [1.0, 1.0, 1.0]):
        monkeypatch.setattr(importers, "_QUALISYS_TO_OPENCV", np.diag(flip))
        wrong = _median_reprojection(import_qualisys(path), keypoints)
        assert wrong > 3 * ours


def test_qualisys_errors(tmp_path):
    p = tmp_path / "c.qca.txt"
    p.write_text("<calibration><cameras></cameras></calibration>")
    with pytest.raises(CalibrationError, match="no <cameras>/<camera> elements"):
        import_qualisys(p)
    p.write_text("<calibration><cameras><camera serial='A'><fov_video left='0' top='0' "
                 "right='99' bottom='99'/></camera></cameras></calibration>")
    with pytest.raises(CalibrationError, match=r"camera A\): <intrinsic> is missing"):
        import_qualisys(p)
    p.write_text("not xml")
    with pytest.raises(CalibrationError, match="not a Qualisys XML calibration"):
        import_qualisys(p)


def test_bodypose3d(shared_data):
    folder = shared_data / "sitstand_office" / "bodypose3d_calibration"
    rig = import_bodypose3d(folder, unit_m=0.01)
    assert rig.names == ["c0", "c1"] and rig.cameras[0].size == (720, 720)
    assert rig.cameras[0].matrix[0, 0] == pytest.approx(900.4857632254283)
    np.testing.assert_allclose(rig.cameras[0].translation,
                               np.array([-3.7714497419971353, 0.5952700116552851,
                                         14.753837487029038]) * 0.01)
    # Projection equals bodypose3d's own P = K [R | T] (in file units scaled to metres).
    X = np.array([[0.1, 0.2, 0.3]])
    und = rig.cameras[0].matrix @ (rig.cameras[0].rotation_matrix @ X[0] +
                                   rig.cameras[0].translation)
    np.testing.assert_allclose(rig.projections()[0] @ np.append(X[0], 1), und)


def test_bodypose3d_errors(tmp_path):
    with pytest.raises(CalibrationError, match=r"no cN\.dat intrinsics files"):
        import_bodypose3d(tmp_path, unit_m=0.01)
    (tmp_path / "c0.dat").write_text("intrinsic:\n1 0 0\n0 1 0\n")
    (tmp_path / "rot_trans_c0.dat").write_text("R:\n1 0 0\n0 1 0\n0 0 1\nT:\n0\n0\n0\n")
    with pytest.raises(CalibrationError, match="'intrinsic:' must have 9 numbers, got 6"):
        import_bodypose3d(tmp_path, unit_m=0.01)
