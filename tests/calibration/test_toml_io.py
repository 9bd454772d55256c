"""The canonical calibration TOML: round trip and field-level errors."""

from __future__ import annotations

import numpy as np
import pytest

from calibration.toml_io import load_rig, save_rig
from iaso.errors import CalibrationError
from tests.rigs import ring_rig


def test_round_trip(tmp_path):
    rig = ring_rig(3)
    path = save_rig(rig, tmp_path / "sub" / "rig.toml")
    back = load_rig(path)
    assert back.names == rig.names and back.up_axis == "+z" and back.world_frame == "synthetic"
    for a, b in zip(rig.cameras, back.cameras, strict=True):
        assert a.size == b.size
        for f in ("matrix", "distortions", "rotation", "translation"):
            np.testing.assert_allclose(getattr(a, f), getattr(b, f))


@pytest.mark.parametrize(("name", "metadata"), [
    ("cam\n2", {}),                             # a camera name with a newline
    ('front "left" \\ cam', {}),                # quotes and a backslash
    ("cam0", {"recorded by": "lab 2"}),          # a metadata key with a space
    ("cam0", {"a.b": "kept flat", "ok": 1.5}),   # a dotted key is one key, not a table
    ("cam0", {"note": "line 1\nline 2\ttab é"}),
])
def test_names_and_metadata_any_text_round_trip(tmp_path, name, metadata):
    """The hand-written TOML writer (before tomli-w) made the first four unreadable or
    turned 'a.b' into a nested table."""
    rig = ring_rig(2)
    rig.cameras[1].name = name
    rig.metadata.update(metadata)
    back = load_rig(save_rig(rig, tmp_path / "rig.toml"))
    assert back.names == ["cam0", name]
    assert {k: back.metadata[k] for k in metadata} == metadata


def test_reads_an_aniposelib_file_with_matrix_rotation_and_no_metadata(tmp_path):
    p = tmp_path / "anipose.toml"
    p.write_text(
        '[cam_0]\nname = "A"\nsize = [640, 480]\nmatrix = [[500, 0, 320], [0, 500, 240], '
        "[0, 0, 1]]\ndistortions = [0.1, 0, 0, 0, 0]\nrotation = [[1, 0, 0], [0, 1, 0], "
        "[0, 0, 1]]\ntranslation = [0, 0, 0]\n"
    )
    rig = load_rig(p)
    assert rig.cameras[0].name == "A" and rig.world_frame == "unspecified"
    np.testing.assert_allclose(rig.cameras[0].rotation, 0, atol=1e-12)


@pytest.mark.parametrize(("body", "message"), [
    ("", r"no \[cam_N\] tables found"),
    ('[cam_0]\nmatrix = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n', r"\[cam_0\]\.size is missing"),
    ('[cam_0]\nsize = [640]\nmatrix = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n',
     r"\[cam_0\]\.size must be 2, got 1"),
    ('[cam_0]\nsize = [640, 480]\nmatrix = [[1, 0], [0, 1]]\n',
     r"\[cam_0\]\.matrix must be 3x3, got 2x2"),
    ('[cam_0]\nsize = [640, 480]\nmatrix = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n'
     'distortions = [1, 2, 3]\n', r"\[cam_0\]\.distortions must have 4, 5, 8, 12 or 14"),
    ('[cam_0]\nsize = [640, 480]\nmatrix = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n'
     'translation = ["a", 0, 0]\n', r"\[cam_0\]\.translation must be numbers"),
    ('[cam_0]\nsize = [640, 480]\nmatrix = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n'
     '[metadata]\nup_axis = "up"\n', r"\[metadata\]\.up_axis must be one of"),
    ("[cam_0\n", "not valid TOML"),
])
def test_field_errors_name_file_and_field(tmp_path, body, message):
    p = tmp_path / "rig.toml"
    p.write_text(body)
    with pytest.raises(CalibrationError, match=message) as info:
        load_rig(p)
    assert str(info.value).startswith(str(p))


def test_missing_file(tmp_path):
    with pytest.raises(CalibrationError, match="calibration file not found"):
        load_rig(tmp_path / "none.toml")
