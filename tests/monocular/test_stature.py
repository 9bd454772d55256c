"""The body's size from the person's height: known skeletons."""

from __future__ import annotations

import numpy as np
import pytest

from iaso.errors import UsageError
from iaso.skeleton import Landmark
from monocular.stature import (
    SHOULDER_HEIGHT_OF_STATURE,
    LiveStature,
    height_scale,
    skeleton_stature_m,
)
from tests.monocular.synthetic import skeleton, walk

L = Landmark


def _segments(p: np.ndarray) -> float:
    """Heel-ankle + ankle-knee + knee-hip + hip-shoulder (mid-points) of frame 0."""
    f = p[0]
    leg = sum(np.linalg.norm(f[a] - f[b]) for a, b in (
        (L.LEFT_ANKLE, L.LEFT_HEEL), (L.LEFT_KNEE, L.LEFT_ANKLE), (L.LEFT_HIP, L.LEFT_KNEE)))
    trunk = np.linalg.norm(0.5 * (f[L.LEFT_SHOULDER] + f[L.RIGHT_SHOULDER])
                           - 0.5 * (f[L.LEFT_HIP] + f[L.RIGHT_HIP]))
    return float(leg + trunk)


def test_stature_is_the_segment_sum_over_the_shoulder_height_ratio_whatever_the_posture():
    room = skeleton(walk(fps=30.0, sit_s=3.0))  # walking, then seated
    want = _segments(room) / SHOULDER_HEIGHT_OF_STATURE
    assert skeleton_stature_m(room) == pytest.approx(want, rel=1e-12)
    seated = room[-30:]
    assert skeleton_stature_m(seated) == pytest.approx(want, rel=1e-12)


def test_the_scale_makes_a_smaller_skeleton_the_person_s_height():
    room = skeleton(walk(fps=30.0))
    height = skeleton_stature_m(room)
    assert height_scale(0.92 * room, height) == pytest.approx(1 / 0.92, rel=1e-12)
    # a frame missing a leg is left out; the other side carries the segment
    partial = room.copy()
    partial[:10, L.LEFT_KNEE] = np.nan
    assert height_scale(partial, height) == pytest.approx(1.0, rel=1e-12)


@pytest.mark.parametrize("height", [0.3, 172.0, float("nan")])
def test_an_implausible_height_is_refused_saying_what_is_expected(height):
    room = skeleton(walk(fps=30.0))
    with pytest.raises(UsageError, match=r"height in metres between 0\.5 and 2\.5"):
        height_scale(room, height)


def test_legs_never_seen_cannot_be_scaled():
    room = skeleton(walk(fps=30.0))
    room[:, [L.LEFT_KNEE, L.RIGHT_KNEE]] = np.nan
    with pytest.raises(ValueError, match="never seen whole"):
        height_scale(room, 1.7)
    with pytest.raises(ValueError, match="shape"):
        skeleton_stature_m(room[:, :20])


def test_live_the_scale_is_the_take_s_over_the_instants_kept():
    """Live: None until the legs are seen whole, then `height_scale` of the instants kept
    (at most ``keep``: a take of any length holds the same)."""
    room = skeleton(walk(fps=30.0))
    height = skeleton_stature_m(room)
    blind = 0.92 * room[0]
    blind[[L.LEFT_KNEE, L.RIGHT_KNEE]] = np.nan
    live = LiveStature(height, keep=40, every=10)
    assert live.update(blind) is None
    got = [live.update(0.92 * f) for f in room[1:121]]
    assert got[-1] == pytest.approx(height_scale(0.92 * room[81:121], height), rel=1e-12)
    assert got[-1] == pytest.approx(1 / 0.92, rel=1e-9) and len(live._seen) == 40
    with pytest.raises(UsageError, match=r"between 0\.5 and 2\.5"):
        LiveStature(172.0)
