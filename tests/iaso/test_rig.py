"""The camera model: what `tests/iaso/test_dlt.py` does not already cover."""

from __future__ import annotations

from iaso.rig import Camera, estimate_up_axis
from tests.rigs import look_at, ring_rig


def test_up_axis_is_estimated_from_the_cameras_own_up():
    assert estimate_up_axis(ring_rig(4).cameras) == "+z"  # level cameras, world Z up
    hanging = [Camera("c", (640, 480), [[500, 0, 320], [0, 500, 240], [0, 0, 1]],
                      rotation=r, translation=t)
               for r, t in (look_at((3.0, 0.5, 0.2), (0, 0, 0), up=(0, -1, 0)),
                            look_at((-3.0, 0.3, 1.0), (0, 0, 0), up=(0, -1, 0)))]
    assert estimate_up_axis(hanging) == "-y"


def test_rotation_matrix_is_scipys_at_every_angle_half_turns_included():
    """`Camera.rotation_matrix` (OpenCV's Rodrigues) is the matrix of scipy's
    ``Rotation.from_rotvec``: random axes and angles, tiny ones, and half turns."""
    import numpy as np
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(3)
    axes = rng.normal(size=(300, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = np.concatenate([rng.uniform(0, np.pi, 200), np.full(50, np.pi),
                             np.pi - np.logspace(-9, -3, 25), np.logspace(-12, -4, 25)])
    for v in axes * angles[:, None]:
        cam = Camera("c", (640, 480), np.eye(3), rotation=v)
        np.testing.assert_allclose(cam.rotation_matrix, Rotation.from_rotvec(v).as_matrix(),
                                   atol=1e-14)
