"""caliscope's camera_array.toml: the charuco_4cam sample, cameras marked ignore."""

from __future__ import annotations

import numpy as np
import pytest

from calibration.importers import caliscope


def test_caliscope_camera_array(shared_data, tmp_path):
    src = shared_data / "charuco_4cam" / "camera_array.toml"
    rig = caliscope.read(src)
    assert rig.names == ["cam_0", "cam_1", "cam_2", "cam_3"]
    c0 = rig.cameras[0]
    assert c0.size == (1280, 720) and c0.matrix[0, 0] == pytest.approx(903.550124089999)
    # rotation is a 3x3 world -> camera matrix, translation metres world -> camera.
    R = np.array([[0.5302040555527485, -0.8353410787251668, -0.14522032113203856],
                  [-0.13087387636468498, 0.08859307015233471, -0.9874326794299774],
                  [0.8377085937011143, 0.5425463575725654, -0.06235191997078319]])
    np.testing.assert_allclose(c0.rotation_matrix, R, atol=1e-9)
    np.testing.assert_allclose(c0.translation, [0.12300856355436324, -0.20907747237613664,
                                                0.6679490544839296])
    # Cameras around a desk: 0.4-1.4 m apart.
    d = np.linalg.norm(rig.cameras[0].position - rig.cameras[1].position)
    assert d == pytest.approx(1.132, abs=0.01)
    text = src.read_text().replace("[cameras.2]\ncam_id =2\nrotation_count = 0\nerror = 0.366"
                                   "\nexposure = -6\ngrid_count = 37\nignore = false",
                                   "[cameras.2]\ncam_id =2\nignore = true")
    (tmp_path / "camera_array.toml").write_text(text)
    assert caliscope.read(tmp_path / "camera_array.toml").names == ["cam_0", "cam_1", "cam_3"]
