"""A live sit/stand switch from the body's vertical movement (causal, pure numpy).

The k-NN on pose shape is slow to call a sit-down: half way down, the trunk leans far
forward, a pose unlike both its standing and its sitting samples, which it often still
votes standing. The movement itself is clearer: the pelvis drops (or rises) from this
person's standing level to their sitting level while the knees bend (or straighten). This
trigger keeps running estimates of the person's two levels of pelvis height and knee
flexion (started from the model's class medians, then followed with an exponential average
over frames the classifier is sure of) and proposes a switch when

* the pelvis is moving towards the other posture (its height changed by at least
  ``move_fraction`` of the distance between the levels over ``move_lag_s``), and
* the knee flexion (averaged over ``move_window_s``) has passed the midpoint between the
  person's levels, and the pelvis height has passed the midpoint (standing up) or
  ``sit_pelvis_fraction`` of the way down (sitting down: with the knees already half bent
  and the pelvis dropping, the sit-down is under way; a slow, forward-leaning one can take
  half a second more to bring the pelvis halfway).

A turn on the spot or a tracking error can lower the pelvis with straight legs (the knee
condition) or bend the legs while the shape stays typical of standing (the caller accepts a
proposal only when the pose is not typical of the current posture).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from classifier.features import FEATURE_NAMES
from classifier.neighbours import SITTING, STANDING

if TYPE_CHECKING:  # the estimator imports scikit-learn; a live take uses `Neighbours`
    from classifier.knn import PostureKNN

FloatArray = npt.NDArray[np.float64]
#: Features followed: knee flexion and pelvis height.
COLUMNS = [FEATURE_NAMES.index("knee_flexion_deg"), FEATURE_NAMES.index("pelvis_height")]
_PELVIS = 1


@dataclass(frozen=True)
class MovementParams:
    """``level_tau_s``: time constant of the level estimates. ``sure_p``: a frame updates
    the level of its label when the standing probability is at least ``sure_p`` (standing)
    or at most ``1 - sure_p`` (sitting). ``move_fraction``, ``move_lag_s``,
    ``move_window_s``, ``sit_pelvis_fraction``: see the module notes."""

    level_tau_s: float = 3.0
    sure_p: float = 0.9
    move_fraction: float = 0.1
    move_lag_s: float = 0.3
    move_window_s: float = 0.1
    sit_pelvis_fraction: float = 0.3


def class_levels(model: PostureKNN) -> tuple[FloatArray, FloatArray]:
    """Median knee flexion and pelvis height of the model's sitting and standing samples.

    Returns
    -------
    sitting, standing : ndarray of shape (2,)
        In the order of `COLUMNS`.
    """
    X = model.samples_[:, COLUMNS] * model.scale_[COLUMNS] + model.mean_[COLUMNS]
    return (np.nanmedian(X[model.labels_ == 0], axis=0),
            np.nanmedian(X[model.labels_ == 1], axis=0))


class MovementTrigger:
    """Causal; call `update` once per usable frame, in time order.

    Parameters
    ----------
    sitting_level, standing_level : array of shape (2,)
        Starting levels of knee flexion and pelvis height (`class_levels`).
    params : MovementParams or None
    """

    def __init__(self, sitting_level: npt.ArrayLike, standing_level: npt.ArrayLike,
                 params: MovementParams | None = None) -> None:
        self.params = params or MovementParams()
        self.levels_ = {SITTING: np.array(sitting_level, dtype=np.float64),
                        STANDING: np.array(standing_level, dtype=np.float64)}
        self._history: deque[tuple[float, FloatArray]] = deque()
        self._last_t_s: float | None = None

    def forget(self) -> None:
        """Drop the movement history (after frames that were not trusted)."""
        self._history.clear()

    def update(self, features: npt.ArrayLike, t_s: float, label: str,
               p_standing: float) -> str | None:
        """Take one frame; return the posture it proposes to switch to, or None.

        Parameters
        ----------
        features : array of shape (6,)
            This frame's features (`classifier.features.FEATURE_NAMES`).
        t_s : float
            Frame time in seconds.
        label : str
            The label currently given (``sitting``, ``standing`` or ``unknown``).
        p_standing : float
            The k-NN standing probability of this frame (NaN if none).
        """
        prm = self.params
        y = np.asarray(features, dtype=np.float64)[COLUMNS]
        dt = 0.0 if self._last_t_s is None else max(t_s - self._last_t_s, 0.0)
        self._last_t_s = t_s
        if np.isnan(y).any():
            return None
        self._adapt(y, dt, label, p_standing)
        self._history.append((t_s, y))
        while self._history and self._history[0][0] < t_s - prm.move_lag_s - prm.move_window_s:
            self._history.popleft()
        old = [v[_PELVIS] for s, v in self._history if s <= t_s - prm.move_lag_s]
        if label not in (SITTING, STANDING) or not old:
            return None
        recent = [v for s, v in self._history if s > t_s - prm.move_window_s]
        now = sum(recent) / len(recent)
        sit, stand = self.levels_[SITTING], self.levels_[STANDING]
        span = stand - sit
        if not (span[_PELVIS] > 0 > span[0]):  # levels crossed over: no midpoint to pass
            return None
        towards_sitting = (now - stand) / (sit - stand)  # 0 at standing, 1 at sitting
        rise = (now[_PELVIS] - sum(old) / len(old)) / span[_PELVIS]
        if label == STANDING and towards_sitting[0] >= 0.5 \
                and towards_sitting[_PELVIS] >= prm.sit_pelvis_fraction \
                and rise <= -prm.move_fraction:
            return SITTING
        if label == SITTING and (towards_sitting <= 0.5).all() and rise >= prm.move_fraction:
            return STANDING
        return None

    def _adapt(self, y: FloatArray, dt: float, label: str, p: float) -> None:
        sure_p = self.params.sure_p
        if (label == STANDING and p >= sure_p) or (label == SITTING and p <= 1.0 - sure_p):
            a = 1.0 - np.exp(-dt / self.params.level_tau_s)
            self.levels_[label] += a * (y - self.levels_[label])
