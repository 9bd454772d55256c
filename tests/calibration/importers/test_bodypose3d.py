"""bodypose3d folders: the office recording's calibration, malformed files."""

from __future__ import annotations

import numpy as np
import pytest

from calibration.importers import bodypose3d
from iaso.errors import CalibrationError


def test_bodypose3d(shared_data):
    folder = shared_data / "sitstand_office" / "bodypose3d_calibration"
    rig = bodypose3d.read(folder, unit_m=0.01)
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
        bodypose3d.read(tmp_path, unit_m=0.01)
    (tmp_path / "c0.dat").write_text("intrinsic:\n1 0 0\n0 1 0\n")
    (tmp_path / "rot_trans_c0.dat").write_text("R:\n1 0 0\n0 1 0\n0 0 1\nT:\n0\n0\n0\n")
    with pytest.raises(CalibrationError, match="'intrinsic:' must have 9 numbers, got 6"):
        bodypose3d.read(tmp_path, unit_m=0.01)
