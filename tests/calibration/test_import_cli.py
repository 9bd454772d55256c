"""``iaso calibration import``."""

from __future__ import annotations

import numpy as np

from calibration.importers import import_qualisys
from calibration.toml_io import load_rig
from iaso.cli import main


def test_qualisys_to_canonical_toml(demo, tmp_path, capsys):
    out = tmp_path / "demo.toml"
    src = demo / "calibration" / "Calib.qca.txt"
    assert main(["calibration", "import", "--from", "qualisys", str(src), "--out", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    rig, ref = load_rig(out), import_qualisys(src)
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
