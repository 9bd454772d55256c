"""The one camera's intrinsics: measured from a file, or assumed from a field of view."""

from __future__ import annotations

import math

import numpy as np
import pytest

from iaso.errors import CalibrationError, UsageError
from iaso.rig import Camera, Rig
from monocular import DEFAULT_FIELD_OF_VIEW_DEG
from monocular.camera import MonoCamera, assumed_camera, measured_camera


def test_an_assumed_camera_has_the_field_of_view_across_its_longer_side():
    cam = assumed_camera("cam0", (1080, 1920), 60.0)  # portrait: the height is longer
    f = cam.camera.matrix[0, 0]
    assert math.degrees(2 * math.atan(960 / f)) == pytest.approx(60.0)
    np.testing.assert_allclose(cam.camera.matrix[:2, 2], [540, 960])
    assert cam.assumed and "assumed" in cam.source and cam.focal_uncertainty > 0


def test_the_default_field_of_view_is_the_documented_one():
    cam = assumed_camera("cam0", (1280, 720))
    assert math.degrees(2 * math.atan(640 / cam.camera.matrix[0, 0])) == pytest.approx(
        DEFAULT_FIELD_OF_VIEW_DEG)


@pytest.mark.parametrize("size", [(0, 720), (640, -1)])
def test_an_unknown_frame_size_gives_no_default(size):
    with pytest.raises(UsageError, match="frame size unknown"):
        assumed_camera("cam0", size)


def test_a_field_of_view_out_of_range_is_refused():
    with pytest.raises(UsageError, match="between 10 and 170"):
        assumed_camera("cam0", (640, 480), 175.0)


def _rig(*names):
    K = np.array([[800.0, 0, 320], [0, 800, 240], [0, 0, 1]])
    return Rig([Camera(n, (640, 480), K, np.full(5, 0.01), np.ones(3), np.ones(3))
                for n in names])


def test_a_measured_camera_is_the_file_s_only_one_without_its_pose():
    cam = measured_camera(_rig("left"), "cam0", "intrinsics.toml")
    assert not cam.assumed and cam.focal_uncertainty == 0.0
    assert cam.source == "intrinsics.toml [left]"
    np.testing.assert_array_equal(cam.camera.rotation, 0.0)
    np.testing.assert_array_equal(cam.camera.translation, 0.0)
    np.testing.assert_array_equal(cam.camera.distortions, 0.01)


def test_a_measured_camera_is_picked_by_name_and_a_missing_name_is_refused():
    assert measured_camera(_rig("a", "b"), "b", "f.toml").camera.name == "b"
    with pytest.raises(CalibrationError, match="none is called 'c'"):
        measured_camera(_rig("a", "b"), "c", "f.toml")


def test_a_camera_survives_session_json():
    cam = assumed_camera("cam0", (640, 480), 70.0)
    back = MonoCamera.from_dict(cam.to_dict(), "session.json")
    np.testing.assert_array_equal(back.camera.matrix, cam.camera.matrix)
    assert (back.source, back.assumed, back.camera.size) == (cam.source, True, (640, 480))
    with pytest.raises(CalibrationError, match=r"session\.json: not a camera"):
        MonoCamera.from_dict({"name": "x"}, "session.json")
