"""Telling a tracking glitch from a posture change, frame by frame (causal, pure numpy).

Skeleton trackers lose the legs for a fraction of a second to a few seconds (the Kinect v2
while the person turns or walks side-on: a leg folded up or held out horizontally while the
person walks). Such frames look seated to a shape classifier; a body cannot produce them:

* a pose no chair-seated or standing person takes: the ankle within a quarter of a leg
  length of the hip height (``pelvis_height`` < 0.25), or the knee bent beyond 140 degrees;
* a jump: a joint angle changing by more than 40 degrees, or the pelvis height by more than
  0.3 leg lengths, from one frame to the next (over 1000 degrees per second at 30 fps, when
  a brisk sit-to-stand stays under about 400).

After such a frame the label is *held*: no switch is allowed (the person is not lost, so the
label does not become unknown either) until the pose is again typical of the held posture
(the glitch is over), or has been plausible for ``recover_s`` (the new pose is real).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from classifier.features import FEATURE_NAMES

FloatArray = npt.NDArray[np.float64]
_ANGLES = [FEATURE_NAMES.index(n) for n in
           ("knee_flexion_deg", "hip_flexion_deg", "thigh_inclination_deg")]
_KNEE = FEATURE_NAMES.index("knee_flexion_deg")
_PELVIS = FEATURE_NAMES.index("pelvis_height")


@dataclass(frozen=True)
class PlausibilityParams:
    """Limits of a plausible pose (see the module notes).

    ``min_pelvis_height``: pelvis height (leg lengths) below which the pose is implausible.
    ``max_knee_flexion_deg``: knee flexion above which it is. ``max_step_deg``: largest
    frame-to-frame change of knee flexion, hip flexion or thigh inclination.
    ``max_step_pelvis``: largest frame-to-frame change of pelvis height. ``recover_s``: how
    long a plausible pose unlike the held posture must last to end the hold.
    """

    min_pelvis_height: float = 0.25
    max_knee_flexion_deg: float = 140.0
    max_step_deg: float = 40.0
    max_step_pelvis: float = 0.3
    recover_s: float = 1.0


def implausible(features: FloatArray, previous: FloatArray | None,
                params: PlausibilityParams | None = None) -> bool:
    """Whether a pose cannot be a real chair-seated or standing body (or a step to it).

    Parameters
    ----------
    features : ndarray of shape (6,)
        This frame's features (`classifier.features.FEATURE_NAMES`), NaN where missing.
    previous : ndarray of shape (6,) or None
        The previous frame's features, None when there is none.
    """
    prm = params or PlausibilityParams()
    if features[_PELVIS] < prm.min_pelvis_height:
        return True
    if features[_KNEE] > prm.max_knee_flexion_deg:
        return True
    if previous is None:
        return False
    step = np.abs(np.append(features[_ANGLES] - previous[_ANGLES],
                            features[_PELVIS] - previous[_PELVIS]))
    limit = np.array([prm.max_step_deg] * len(_ANGLES) + [prm.max_step_pelvis])
    return bool(np.any(step > limit))  # NaN steps compare False: not evidence of a jump


class PlausibilityGuard:
    """Causal hold state; call `update` once per frame, in time order."""

    def __init__(self, params: PlausibilityParams | None = None) -> None:
        self.params = params or PlausibilityParams()
        self._previous: FloatArray | None = None
        self._holding = False
        self._plausible_since_s: float | None = None

    def update(self, features: npt.ArrayLike, t_s: float, typical_of_label: bool) -> bool:
        """Whether to hold the current label at this frame.

        Parameters
        ----------
        features : array of shape (6,)
            This frame's features; all NaN when there is no pose (nothing changes).
        t_s : float
            Frame time in seconds.
        typical_of_label : bool
            Whether this pose is typical of the label currently held (its class vote and
            class distance, `classifier.evidence.posture_evidence`); True ends a hold.
        """
        f = np.asarray(features, dtype=np.float64)
        if np.isnan(f).all():
            return False
        bad = implausible(f, self._previous, self.params)
        self._previous = f
        if bad:
            self._holding, self._plausible_since_s = True, None
        elif self._holding:
            if self._plausible_since_s is None:
                self._plausible_since_s = t_s
            if typical_of_label or t_s - self._plausible_since_s >= self.params.recover_s:
                self._holding = False
        return self._holding
