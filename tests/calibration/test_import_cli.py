"""``iaso calibration import``."""

from __future__ import annotations

import numpy as np
import pytest

from calibration.importers import opencv_yaml, qualisys
from calibration.toml_io import load_rig
from iaso.cli import main


def test_qualisys_to_canonical_toml(demo, tmp_path, capsys):
    out = tmp_path / "demo.toml"
    src = demo / "calibration" / "Calib.qca.txt"
    assert main(["calibration", "import", "--from", "qualisys", str(src), "--out", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    rig, ref = load_rig(out), qualisys.read(src)
    assert rig.names == ref.names and rig.up_axis == "+z"
    np.testing.assert_allclose(rig.projections(), ref.projections())


def test_bodypose3d_needs_its_unit(shared_data, tmp_path, capsys):
    folder = shared_data / "sitstand_office" / "bodypose3d_calibration"
    assert main(["calibration", "import", "--from", "bodypose3d", str(folder),
                 "--out", str(tmp_path / "b.toml")]) == 2
    assert "--unit-m is required for bodypose3d" in capsys.readouterr().err
    assert main(["calibration", "import", "--from", "bodypose3d", str(folder), "--unit-m",
                 "0.01", "--out", str(tmp_path / "b.toml")]) == 0
    assert load_rig(tmp_path / "b.toml").cameras[1].size == (720, 720)


def test_caliscope_and_temugeb_to_toml_and_opencv_yaml(shared_data, tmp_path, capsys):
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
    back = opencv_yaml.read(yml)
    assert back.cameras[1].translation[0] == pytest.approx(-0.30118, abs=1e-5)
