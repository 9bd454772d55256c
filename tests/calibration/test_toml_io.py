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
    ("cam1", {"recorded by": "lab 2"}),          # a metadata key with a space
    ("cam1", {"a.b": "kept flat", "ok": 1.5}),   # a dotted key is one key, not a table
    ("cam1", {"note": "line 1\nline 2\ttab é"}),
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


_CAM = {"name": '"cam01"', "size": "[640, 480]",
        "matrix": "[[500.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]]",
        "distortions": "[0.1, -0.05, 0.0, 0.0, 0.0]", "rotation": "[0.0, 0.0, 0.0]",
        "translation": "[0.0, 0.0, 0.0]"}
_CAM2 = dict(_CAM, name='"cam02"', translation="[-0.5, 0.0, 0.0]")


def _rig_text(cam0=None, cam1=None, before="", after="") -> str:
    tables = [("cam_0", cam0 or _CAM), ("cam_1", cam1 or _CAM2)]
    body = "".join(f"[{t}]\n" + "".join(f"{k} = {v}\n" for k, v in c.items()) for t, c in tables)
    return before + body + after


# Every field of a camera, each way it was found broken (the 40 malformed files and
# more): one line naming the file, the table and the field, never a traceback.
@pytest.mark.parametrize(("field", "value", "message"), [
    ("name", "3", r"\[cam_0\]\.name must be non-empty text, got 3"),
    ("name", '" "', r"\[cam_0\]\.name must be non-empty text, got ' '"),
    ("size", "[640.5, 480]", r"\[cam_0\]\.size must be two positive integers"),
    ("size", "[0, 480]", r"\[cam_0\]\.size must be two positive integers"),
    ("size", "[1e9, 480]", r"\[cam_0\]\.size must be two positive integers \[width, height\] "
                           r"up to 100000"),
    ("size", '"640x480"', r"\[cam_0\]\.size must be numbers, got '640x480'"),
    ("matrix", "[[500.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 0.0]]",
     r"\[cam_0\]\.matrix last row must be \[0, 0, 1\], got \[0, 0, 0\]"),
    ("matrix", "[[500.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 2.0]]",
     r"\[cam_0\]\.matrix last row must be \[0, 0, 1\], got \[0, 0, 2\]"),
    ("matrix", "[[500.0, 0.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]]",
     r"\[cam_0\]\.matrix must be numbers"),
    ("matrix", "[[nan, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]]",
     r"\[cam_0\]\.matrix contains NaN or infinity"),
    ("matrix", "[[-500.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]]",
     r"\[cam_0\]\.matrix must have positive focal lengths"),
    ("matrix", "[[1e308, 0.0, 320.0], [0.0, 1e308, 240.0], [0.0, 0.0, 1.0]]",
     r"\[cam_0\]\.matrix must have positive focal lengths below 1e\+06 px"),
    ("matrix", "[[500.0, 0.0, 3200.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]]",
     r"\[cam_0\]\.matrix principal point \(3200, 240\) is off the 640x480 image"),
    ("distortions", '["a", 0.0, 0.0, 0.0, 0.0]', r"\[cam_0\]\.distortions must be numbers"),
    ("distortions", "[nan, 0.0, 0.0, 0.0, 0.0]", r"\[cam_0\]\.distortions contains NaN"),
    ("distortions", "[[0.1], [0.0, 0.0, 0.0, 0.0]]", r"\[cam_0\]\.distortions must be numbers"),
    ("distortions", '"x"', r"\[cam_0\]\.distortions must be numbers, got 'x'"),
    ("distortions", "[1e6, 0.0, 0.0, 0.0, 0.0]",
     r"\[cam_0\]\.distortions values must be within ±1000"),
    ("rotation", '["x", "y", "z"]', r"\[cam_0\]\.rotation must be numbers"),
    ("rotation", "[[1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]",
     r"\[cam_0\]\.rotation must be numbers"),
    ("rotation", "[0.0, 0.0]", r"\[cam_0\]\.rotation must be 3 \(a rotation vector\) or 3x3"),
    ("rotation", "[[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]",
     r"\[cam_0\]\.rotation is not a rotation: R @ R\.T differs from I by 0\.5"),
    ("rotation", "[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]",
     r"\[cam_0\]\.rotation is a reflection \(determinant -1\)"),
    ("rotation", "[180.0, 0.0, 0.0]", r"\[cam_0\]\.rotation must be a rotation vector in "
                                      r"radians .*got \[180, 0, 0\]: degrees\?"),
    ("rotation", "[1e308, 0.0, 0.0]", r"\[cam_0\]\.rotation must be a rotation vector"),
    ("translation", "[1e308, 0.0, 0.0]", r"\[cam_0\]\.translation puts the camera inf m"),
    ("translation", "[2500.0, 0.0, 0.0]", r"\[cam_0\]\.translation puts the camera 2500 m from "
                                          r"the origin; it must be in metres \(millimetres\?\)"),
    ("translation", "[[0.0], [0.0, 0.0]]", r"\[cam_0\]\.translation must be numbers"),
    ("fisheye", "true", r"\[cam_0\]\.fisheye = true: fisheye lenses are not supported"),
    ("fisheye", '"yes"', r"\[cam_0\]\.fisheye must be true or false"),
])
def test_every_bad_camera_field_is_named(tmp_path, field, value, message):
    p = tmp_path / "rig.toml"
    p.write_text(_rig_text(dict(_CAM, **{field: value})))
    with pytest.raises(CalibrationError, match=message) as info:
        load_rig(p)
    assert str(info.value).startswith(f"{p}: [cam_0].{field}")


@pytest.mark.parametrize(("text", "message"), [
    (_rig_text(before='metadata = "x"\n'), r"metadata must be a \[metadata\] table, got 'x'"),
    (_rig_text(after='[metadata]\nworld_frame = [1]\n'),
     r"\[metadata\]\.world_frame must be text"),
    (_rig_text(cam1=dict(_CAM2, name='"cam01"')),
     r"camera names must be unique: \[cam_0\] and \[cam_1\] are both named 'cam01'"),
])
def test_bad_tables_and_names_are_named(tmp_path, text, message):
    p = tmp_path / "rig.toml"
    p.write_text(text)
    with pytest.raises(CalibrationError, match=message):
        load_rig(p)


def test_a_rounded_rotation_matrix_is_read_as_the_nearest_rotation(tmp_path):
    import cv2

    R = cv2.Rodrigues(np.array([0.3, -0.2, 0.1]))[0]
    p = tmp_path / "rig.toml"
    rows = ", ".join("[" + ", ".join(f"{v:.4f}" for v in r) + "]" for r in R)
    p.write_text(_rig_text(dict(_CAM, rotation=f"[{rows}]")))
    np.testing.assert_allclose(load_rig(p).cameras[0].rotation, [0.3, -0.2, 0.1], atol=1e-4)
