"""Left and right kept on their sides when MediaPipe, seeing one camera, takes a person's
front for their back for a while.

Then every left landmark is labelled right and the other way round, together: the body's
heading in MediaPipe's world landmarks (the normal of the hips and shoulders, in the
camera's horizontal x-z plane) jumps by about 180 degrees from one frame to the next, which
no person turns (the pose2sim demo's cam02, full model: 27 of 100 frames, in two runs). The
labelling of each frame, MediaPipe's or its mirror (`iaso.skeleton.MIRROR_PERMUTATION`),
is chosen so that the heading turns least over the take (a two-state Viterbi over the
frames, ties broken towards MediaPipe's own labels); live, causally, a frame whose heading
jumps by more than ``jump_deg`` from the previous one toggles the labelling.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from iaso.skeleton import MIRROR_PERMUTATION, Landmark

FloatArray = npt.NDArray[np.float64]
_PERM = np.asarray(MIRROR_PERMUTATION)
_L = Landmark
#: Cost (degrees of turning) of a frame labelled against MediaPipe, so that of two
#: labellings that turn equally, MediaPipe's wins.
OWN_LABELS_DEG = 1.0


def heading_deg(world: npt.ArrayLike) -> FloatArray:
    """The body's heading (degrees) in the camera's x-z plane from world landmarks
    (..., 33, 3): the normal of the hip and shoulder lines and the trunk; NaN without them."""
    w = np.asarray(world, dtype=np.float64)
    lr = (w[..., _L.LEFT_HIP, :] - w[..., _L.RIGHT_HIP, :]) \
        + (w[..., _L.LEFT_SHOULDER, :] - w[..., _L.RIGHT_SHOULDER, :])
    up = 0.5 * (w[..., _L.LEFT_SHOULDER, :] + w[..., _L.RIGHT_SHOULDER, :]
                - w[..., _L.LEFT_HIP, :] - w[..., _L.RIGHT_HIP, :])
    n = np.cross(lr, up)
    return np.degrees(np.arctan2(n[..., 0], n[..., 2]))


def _turn(a: FloatArray, b: FloatArray) -> FloatArray:
    """Absolute angle (degrees, 0..180) between headings."""
    return np.abs((a - b + 180.0) % 360.0 - 180.0)


def mirrored_frames(world: npt.ArrayLike) -> npt.NDArray[np.bool_]:
    """Which frames (F,) to relabel left <-> right (module docstring), from world landmarks
    (F, 33, 3). Frames without a heading cut the take into runs decided on their own."""
    h = heading_deg(world)
    F = h.size
    out = np.zeros(F, dtype=bool)
    ok = np.isfinite(h)
    start = 0
    while start < F:
        while start < F and not ok[start]:
            start += 1
        stop = start
        while stop < F and ok[stop]:
            stop += 1
        if stop > start:
            out[start:stop] = _viterbi(h[start:stop])
        start = stop
    return out


def _viterbi(h: FloatArray) -> npt.NDArray[np.bool_]:
    """Two-state labelling (False: MediaPipe's, True: mirrored) of one run of headings."""
    n = h.size
    cost = np.array([0.0, OWN_LABELS_DEG])
    back = np.zeros((n, 2), dtype=np.int64)
    for f in range(1, n):
        new = np.empty(2)
        for s in (0, 1):
            here = h[f] + 180.0 * s
            steps = cost + _turn(here, h[f - 1] + 180.0 * np.arange(2))
            back[f, s] = int(np.argmin(steps))
            new[s] = steps[back[f, s]] + OWN_LABELS_DEG * s
        cost = new
    state = int(np.argmin(cost))
    out = np.zeros(n, dtype=bool)
    for f in range(n - 1, -1, -1):
        out[f] = bool(state)
        state = back[f, state]
    return out


def mirror(points: npt.ArrayLike, frames: npt.ArrayLike) -> FloatArray:
    """Landmarks (F, 33, k) with left and right exchanged in ``frames`` (F,) bool."""
    p = np.array(points, dtype=np.float64, copy=True)
    sel = np.asarray(frames, dtype=bool)
    p[sel] = p[sel][:, _PERM]
    return p


class LiveLabels:
    """The causal version: toggles the labelling where the heading jumps by more than
    ``jump_deg`` from the previous instant's (no person turns 120 degrees between frames)."""

    def __init__(self, jump_deg: float = 120.0):
        self.jump_deg = jump_deg
        self.mirrored = False
        self._last: float | None = None

    def update(self, keypoints: FloatArray, world: FloatArray) -> tuple[FloatArray, FloatArray]:
        """One instant's (keypoints (33, 3), world (33, 3)), relabelled when needed."""
        h = float(heading_deg(world))
        if not np.isfinite(h):
            self._last = None
            return keypoints, world
        if self._last is not None and _turn(np.array(h), np.array(self._last)) > self.jump_deg:
            self.mirrored = not self.mirrored
        self._last = h
        if self.mirrored:
            return keypoints[_PERM], world[_PERM]
        return keypoints, world
