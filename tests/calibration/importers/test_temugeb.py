"""TemugeB's stereo calibration output: the reference result, the image size from its YAML."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from calibration.importers import temugeb
from iaso.errors import CalibrationError


def test_temugeb_files(shared_data, tmp_path):
    folder = shared_data / "stereo_chessboard" / "reference_result"
    rig = temugeb.read(folder, unit_m=0.01)
    assert rig.names == ["camera0", "camera1"]
    assert rig.cameras[1].size == (1280, 720)  # from ../calibration_settings.yaml
    np.testing.assert_allclose(rig.cameras[1].translation, [-0.3011817812152031,
                                                            0.08814552136551228,
                                                            -0.010275385147439609])
    assert rig.cameras[1].matrix[0, 0] == pytest.approx(985.2056475083342)
    for f in folder.iterdir():
        shutil.copy(f, tmp_path)
    with pytest.raises(CalibrationError, match="image size unknown"):
        temugeb.read(tmp_path, unit_m=0.01)
    assert temugeb.read(tmp_path, unit_m=0.01, size=(1280, 720)).cameras[0].size == (1280, 720)
