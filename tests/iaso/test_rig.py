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
