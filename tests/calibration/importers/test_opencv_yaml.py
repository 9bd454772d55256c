"""OpenCV FileStorage calibrations, both ways: our layout, calibration.cpp's and stereo_calib's."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from calibration.importers import opencv_yaml
from iaso.errors import CalibrationError
from tests.rigs import ring_rig


def test_opencv_yaml_round_trip(tmp_path):
    rig = ring_rig(3)
    path = opencv_yaml.write(rig, tmp_path / "rig.yml")
    back = opencv_yaml.read(path)
    assert back.names == rig.names and back.up_axis == "+z" and back.world_frame == "synthetic"
    for a, b in zip(rig.cameras, back.cameras, strict=True):
        assert a.size == b.size
        np.testing.assert_allclose(b.matrix, a.matrix)
        np.testing.assert_allclose(b.distortions, a.distortions)
        np.testing.assert_allclose(b.position, a.position, atol=1e-12)
    # What OpenCV itself reads back.
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    np.testing.assert_allclose(fs.getNode("cam_1").getNode("camera_matrix").mat(),
                               rig.cameras[1].matrix)
    fs.release()


def test_opencv_calibration_sample_file(tmp_path):
    """The layout OpenCV's calibration.cpp sample writes."""
    path = tmp_path / "out_camera_data.yml"
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", 640)
    fs.write("image_height", 480)
    K = np.array([[536.0, 0, 342.4], [0, 536.0, 235.5], [0, 0, 1]])
    fs.write("camera_matrix", K)
    fs.write("distortion_coefficients", np.array([[-0.27, 0.02, 0.001, -0.0003, 0.2]]).T)
    fs.release()
    rig = opencv_yaml.read(path)
    assert len(rig) == 1 and rig.cameras[0].size == (640, 480)
    np.testing.assert_allclose(rig.cameras[0].matrix, K)
    assert rig.cameras[0].distortions[0] == pytest.approx(-0.27)


def test_opencv_stereo_calib_files(tmp_path):
    intr = tmp_path / "intrinsics.yml"
    fs = cv2.FileStorage(str(intr), cv2.FILE_STORAGE_WRITE)
    for key, val in (("M1", np.eye(3) * 500), ("D1", np.zeros((1, 5))),
                     ("M2", np.eye(3) * 510), ("D2", np.zeros((1, 5)))):
        fs.write(key, val)
    fs.release()
    fs = cv2.FileStorage(str(tmp_path / "extrinsics.yml"), cv2.FILE_STORAGE_WRITE)
    fs.write("R", np.eye(3))
    fs.write("T", np.array([[-3.33], [0.04], [0.02]]))
    fs.release()
    with pytest.raises(CalibrationError, match="do not record the image size"):
        opencv_yaml.read(intr, unit_m=0.025)
    rig = opencv_yaml.read(intr, unit_m=0.025, size=(640, 480))
    np.testing.assert_allclose(rig.cameras[1].translation, [-0.08325, 0.001, 0.0005])


def test_not_an_opencv_calibration(tmp_path):
    path = tmp_path / "x.yml"
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    fs.write("something", 1)
    fs.release()
    with pytest.raises(CalibrationError, match="not an OpenCV calibration this reader knows"):
        opencv_yaml.read(path)
    with pytest.raises(CalibrationError, match="not found"):
        opencv_yaml.read(tmp_path / "missing.yml")
