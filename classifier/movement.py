"""Where the body's own sit/stand movement lies inside a labelled transition (pure numpy).

Labellers disagree about where a transition starts and ends (the Kinect TUG phase 1 starts
before the body moves, phase 5 includes turning on the spot while still standing), so the
middle of a labelled transition need not be the middle of the posture change. This module
gives a label-independent reference for it: the frame where the pelvis height (hip above
ankle along the up axis over leg length, `classifier.features.FEATURE_NAMES` column
``pelvis_height``) crosses halfway between its level just before and just after the
transition. Delays measured from it (`classifier.evaluation.evaluate` ``middles``) say
how late a classifier is relative to the body, whatever the labelling convention.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from classifier.evaluation import SIT_TO_STAND, find_transitions
from classifier.temporal import centred_mean

#: Frames on each side of a transition whose median pelvis height is its level there.
LEVEL_FRAMES = 10


def pelvis_middles(
    truth: npt.ArrayLike, pelvis_height: npt.ArrayLike, fps: float, *,
    smooth_s: float = 0.2, level_frames: int = LEVEL_FRAMES, min_change: float = 0.05,
) -> dict[int, float]:
    """Frame of the halfway crossing of the pelvis height in every directed transition.

    Parameters
    ----------
    truth : array of shape (N,), str
        Reference labels (sitting | standing | transition | "").
    pelvis_height : array of shape (N,)
        Pelvis height per frame (NaN where missing).
    fps : float
        Frame rate (for the ``smooth_s`` centred moving average).
    smooth_s : float, default 0.2
        Length of the centred moving average applied before looking for the crossing.
    level_frames : int, default 10
        Frames just before and just after the transition whose median is the level there.
    min_change : float, default 0.05
        Smallest change of level (leg lengths) taken for a movement.

    Returns
    -------
    middles : dict of int to float
        Transition first frame -> frame of the first crossing, inside the transition, of
        the level halfway between the two sides (in the transition's direction). A
        transition without a direction, without levels on both sides, whose pelvis does not
        end ``min_change`` higher (sit->stand) or lower (stand->sit) than it started, or
        never crosses halfway, is left out.
    """
    h = np.asarray(pelvis_height, dtype=np.float64)
    t = np.asarray(truth).astype(str)
    if h.shape != t.shape or h.ndim != 1:
        raise ValueError(f"truth and pelvis_height must be (N,) arrays, got {t.shape} and "
                         f"{h.shape}")
    if not fps > 0:
        raise ValueError(f"fps must be positive, got {fps}")
    hs = centred_mean(h, np.arange(h.size) / fps, smooth_s)
    out: dict[int, float] = {}
    for tr in find_transitions(t):
        if tr.direction is None:
            continue
        before = hs[max(0, tr.first - level_frames): tr.first]
        after = hs[tr.last + 1: tr.last + 1 + level_frames]
        if np.isnan(before).all() or np.isnan(after).all():
            continue
        lo, hi = np.nanmedian(before), np.nanmedian(after)
        rising = tr.direction == SIT_TO_STAND
        if (hi - lo) * (1 if rising else -1) < min_change:  # no movement the expected way
            continue
        half = (lo + hi) / 2.0
        seg = hs[tr.first: tr.last + 1]
        crossed = seg >= half if rising else seg <= half
        idx = np.flatnonzero(crossed)
        if idx.size:
            out[tr.first] = float(tr.first + idx[0])
    return out
