"""The body's size from the person's height (pure numpy).

MediaPipe's world landmarks are the skeleton of an average-sized adult, and one camera judges
distance by size: a taller person is placed too close and a shorter one too far, and every
distance and speed of the take is off by the same factor (about 8 % on the pose2sim demo).
A clinic measures the patient's height; scaled to it, the skeleton is placed at its depth.

The skeleton's stature comes from segments whose length does not change with posture:
standing shoulder height is 0.818 of stature, the sum of the ankle height (0.039), the shank
(0.246), the thigh (0.245) and the trunk from hip to shoulder (0.288) (Drillis & Contini
1966, as tabulated in Winter, Biomechanics and Motor Control of Human Movement, table 4.1).
Each segment's length is its median over the take (left and right averaged), so sitting,
bending or walking does not change it. MediaPipe's landmarks are not the anatomical points of
those tables (its hip is near the joint centre, its heel on the back of the shoe); the ratio
is what `scripts/evaluate_monocular.py --height` measures.
"""

from __future__ import annotations

import contextlib
from collections import deque

import numpy as np
import numpy.typing as npt

from iaso.errors import UsageError
from iaso.skeleton import Landmark

FloatArray = npt.NDArray[np.float64]

#: Standing shoulder height as a fraction of stature (Drillis & Contini 1966).
SHOULDER_HEIGHT_OF_STATURE = 0.818
#: Heights accepted for a person (metres): a typing slip (172 for 1.72) is refused.
MIN_HEIGHT_M, MAX_HEIGHT_M = 0.5, 2.5

_L = Landmark
#: (upper, lower) landmark pairs per side of the segments summed to the shoulder height.
_SEGMENTS = {
    "ankle height": ((_L.LEFT_ANKLE, _L.LEFT_HEEL), (_L.RIGHT_ANKLE, _L.RIGHT_HEEL)),
    "shank": ((_L.LEFT_KNEE, _L.LEFT_ANKLE), (_L.RIGHT_KNEE, _L.RIGHT_ANKLE)),
    "thigh": ((_L.LEFT_HIP, _L.LEFT_KNEE), (_L.RIGHT_HIP, _L.RIGHT_KNEE)),
}


def check_height(height_m: float, what: str = "--height-m") -> float:
    """``height_m`` as a float in [`MIN_HEIGHT_M`, `MAX_HEIGHT_M`]; `UsageError` otherwise."""
    h = float(height_m)
    if not MIN_HEIGHT_M <= h <= MAX_HEIGHT_M:
        raise UsageError(f"{what}: a person's height in metres between {MIN_HEIGHT_M} and "
                         f"{MAX_HEIGHT_M} is expected, got {height_m:g}")
    return h


def skeleton_stature_m(points: npt.ArrayLike) -> float:
    """Stature (metres) of the skeleton ``points`` (F, 33, 3) by the segment sum of the
    module docstring; NaN when a segment is never seen."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 3 or p.shape[1:] != (len(Landmark), 3):
        raise ValueError(f"points must have shape (F, 33, 3), got {p.shape}")
    total = 0.0
    for pairs in _SEGMENTS.values():
        sides = np.stack([np.linalg.norm(p[:, a] - p[:, b], axis=-1) for a, b in pairs])
        seen = np.isfinite(sides).sum(axis=0)
        mean = np.where(seen > 0, np.nansum(sides, axis=0) / np.maximum(seen, 1), np.nan)
        total += _median(mean)
    hips = 0.5 * (p[:, _L.LEFT_HIP] + p[:, _L.RIGHT_HIP])
    shoulders = 0.5 * (p[:, _L.LEFT_SHOULDER] + p[:, _L.RIGHT_SHOULDER])
    total += _median(np.linalg.norm(shoulders - hips, axis=-1))
    return total / SHOULDER_HEIGHT_OF_STATURE


def height_scale(world: npt.ArrayLike, height_m: float) -> float:
    """The factor that makes the world landmarks ``world`` (F, 33, 3) a skeleton of
    ``height_m``; `UsageError` for an implausible height, `ValueError` when the legs or trunk
    are never seen."""
    h = check_height(height_m)
    stature = skeleton_stature_m(world)
    if not np.isfinite(stature) or stature <= 0:
        raise ValueError("the legs and trunk are never seen whole: the body's size cannot be "
                         "scaled to the person's height")
    return h / stature


class LiveStature:
    """`height_scale` as a live take goes (``iaso record`` with one camera): over the world
    landmarks of its last ``keep`` instants (bounded), recomputed at instants 1, 2, 4, ...,
    32 and then every ``every``; None until the legs and trunk have been seen whole.

    Parameters
    ----------
    height_m : the person's measured height (checked as `check_height` does).
    keep, every : instants the segments' medians are taken over, and between recomputes.
    """

    def __init__(self, height_m: float, keep: int = 900, every: int = 30):
        self.height_m = check_height(height_m)
        self._seen: deque[FloatArray] = deque(maxlen=keep)
        self._count, self._every = 0, every
        self.scale: float | None = None

    def update(self, world: npt.ArrayLike) -> float | None:
        """The factor after one more instant's world landmarks ``world`` (33, 3)."""
        self._seen.append(np.asarray(world, dtype=np.float64))
        self._count += 1
        n = self._count
        if self.scale is None or (n <= 32 and n & (n - 1) == 0) or n % self._every == 0:
            with contextlib.suppress(ValueError):  # legs or trunk not seen whole yet
                self.scale = height_scale(np.stack(self._seen), self.height_m)
        return self.scale


def _median(values: FloatArray) -> float:
    v = values[np.isfinite(values)]
    return float(np.median(v)) if v.size else float("nan")
