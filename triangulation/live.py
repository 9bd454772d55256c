"""Live triangulation (``iaso record``): robust triangulation of each synchronised frame,
then a causal One-Euro filter. Holds the little state live use needs (the filter and the
previous frame's points, which resolve two-camera swap ties by continuity).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from iaso.rig import Rig
from triangulation.filters import OneEuroFilter
from triangulation.robust import RobustResult, RobustSettings, triangulate_robust

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class LiveFrame:
    """One processed frame.

    raw : RobustResult with F = 1
    points : ndarray of shape (33, 3)
        One-Euro filtered points (metres).
    """

    raw: RobustResult
    points: FloatArray


class LiveTriangulator:
    """Per-frame robust triangulation + One-Euro smoothing.

    Parameters
    ----------
    rig : Rig with C >= 2 cameras.
    settings : RobustSettings, optional
    smoother : OneEuroFilter, optional
        Default ``OneEuroFilter()``.
    """

    def __init__(self, rig: Rig, settings: RobustSettings | None = None,
                 smoother: OneEuroFilter | None = None) -> None:
        self.rig = rig
        self.settings = settings or RobustSettings()
        self.smoother = smoother if smoother is not None else OneEuroFilter()
        self._previous: FloatArray | None = None

    def update(self, t_s: float, keypoints: FloatArray,
               world: FloatArray | None = None) -> LiveFrame:
        """Process one synchronised frame.

        Parameters
        ----------
        t_s : float
            Capture time of the frame (seconds, increasing).
        keypoints : ndarray of shape (C, 33, 3)
        world : ndarray of shape (C, 33, 3), optional
        """
        kp = np.asarray(keypoints, dtype=np.float64)[:, None]
        wl = None if world is None else np.asarray(world, dtype=np.float64)[:, None]
        raw, points = self.update_batch(np.array([t_s]), kp, wl)
        return LiveFrame(raw, points[0])

    def update_batch(self, t_s: FloatArray, keypoints: FloatArray,
                     world: FloatArray | None = None) -> tuple[RobustResult, FloatArray]:
        """Process F consecutive frames at once: the same triangulation and causal filter as
        F calls of `update` (swap ties follow the frame before each, within the batch too),
        with one batched triangulation instead of F, for takes that need no per-frame answer.

        Parameters
        ----------
        t_s : ndarray of shape (F,)
        keypoints : ndarray of shape (C, F, 33, 3)
        world : ndarray of shape (C, F, 33, 3), optional

        Returns
        -------
        raw : RobustResult with F frames
        points : ndarray of shape (F, 33, 3), One-Euro filtered
        """
        raw = triangulate_robust(self.rig, keypoints, world, self.settings,
                                 previous=self._previous)
        if len(t_s):
            self._previous = raw.points[-1]
        points = np.stack([self.smoother(float(t), p) for t, p in zip(t_s, raw.points,
                                                                        strict=True)]) \
            if len(t_s) else raw.points.copy()
        return raw, points
