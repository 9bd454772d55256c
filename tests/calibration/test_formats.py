"""OpenCV YAML (both ways), caliscope and TemugeB files, and 'iaso calibration import'."""

from __future__ import annotations

import shutil

import cv2
import numpy as np
import pytest

from calibration.formats import import_caliscope, import_temugeb, load_opencv_yaml, save_opencv_yaml
from calibration.importers import IMPORTERS
from calibration.toml_io import load_rig
from iaso.cli import main
from iaso.errors import CalibrationError
from tests.rigs import ring_rig


def test_opencv_yaml_round_trip(tmp_path):
    rig = ring_rig(3)
    path = save_opencv_yaml(rig, tmp_path / "rig.yml")
    back = load_opencv_yaml(path)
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
    rig = load_opencv_yaml(path)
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
        load_opencv_yaml(intr, unit_m=0.025)
    rig = load_opencv_yaml(intr, unit_m=0.025, size=(640, 480))
    np.testing.assert_allclose(rig.cameras[1].translation, [-0.08325, 0.001, 0.0005])


def test_not_an_opencv_calibration(tmp_path):
    path = tmp_path / "x.yml"
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    fs.write("something", 1)
    fs.release()
    with pytest.raises(CalibrationError, match="not an OpenCV calibration this reader knows"):
        load_opencv_yaml(path)
    with pytest.raises(CalibrationError, match="not found"):
        load_opencv_yaml(tmp_path / "missing.yml")


def test_caliscope_camera_array(shared_data, tmp_path):
    src = shared_data / "charuco_4cam" / "camera_array.toml"
    rig = import_caliscope(src)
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
    assert import_caliscope(tmp_path / "camera_array.toml").names == ["cam_0", "cam_1", "cam_3"]


def test_temugeb_files(shared_data, tmp_path):
    folder = shared_data / "stereo_chessboard" / "reference_result"
    rig = import_temugeb(folder, unit_m=0.01)
    assert rig.names == ["camera0", "camera1"]
    assert rig.cameras[1].size == (1280, 720)  # from ../calibration_settings.yaml
    np.testing.assert_allclose(rig.cameras[1].translation, [-0.3011817812152031,
                                                            0.08814552136551228,
                                                            -0.010275385147439609])
    assert rig.cameras[1].matrix[0, 0] == pytest.approx(985.2056475083342)
    for f in folder.iterdir():
        shutil.copy(f, tmp_path)
    with pytest.raises(CalibrationError, match="image size unknown"):
        import_temugeb(tmp_path, unit_m=0.01)
    assert import_temugeb(tmp_path, unit_m=0.01, size=(1280, 720)).cameras[0].size == (1280, 720)


def test_import_command(shared_data, tmp_path, capsys):
    assert {"caliscope", "temugeb", "opencv-yaml", "qualisys", "bodypose3d"} <= set(IMPORTERS)
    out = tmp_path / "caliscope.toml"
    assert main(["calibration", "import", "--from", "caliscope",
                 str(shared_data / "charuco_4cam" / "camera_array.toml"), "--out", str(out)]) == 0
    assert len(load_rig(out)) == 4
    yml = tmp_path / "temugeb.yml"
    args = ["calibration", "import", "--from", "temugeb",
            str(shared_data / "stereo_chessboard" / "reference_result")]
    assert main(args) == 2
    assert "--unit-m is required for temugeb" in capsys.readouterr().err
    assert main([*args, "--unit-m", "0.01", "--to", "opencv-yaml", "--out", str(yml)]) == 0
    back = load_opencv_yaml(yml)
    assert back.cameras[1].translation[0] == pytest.approx(-0.30118, abs=1e-5)
