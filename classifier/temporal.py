"""Turning per-frame standing probabilities into stable labels.

Both modes share one rule: the label changes only when the (smoothed) probability has
crossed to the far side of a hysteresis band, and not before the current label has been held
for ``min_dwell_s``; a person lost for longer than ``lost_after_s`` becomes "unknown".

* live (`CausalStabilizer`): a short causal moving average, then the hysteresis state
  machine; the switch is reported when it is decided (small lag).
* offline (`stabilize_offline`): a centred moving average, the same state machine, and each
  switch moved back to where the smoothed probability crossed 0.5 (no lag).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from classifier.knn import SITTING, STANDING, UNKNOWN

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class StabilityParams:
    """Thresholds of the state machine.

    ``enter_standing`` / ``enter_sitting``: smoothed standing probability beyond which the
    label switches (hysteresis band between them). ``window_s``: moving-average length
    (causal in live mode, centred offline). ``min_dwell_s``: shortest time a label is held.
    ``lost_after_s``: how long without a usable pose before the label becomes unknown.
    """

    enter_standing: float = 0.7
    enter_sitting: float = 0.3
    window_s: float = 0.15
    min_dwell_s: float = 0.5
    lost_after_s: float = 0.5


def _label_of(p: float, prev: str, params: StabilityParams) -> str:
    if p >= params.enter_standing:
        return STANDING
    if p <= params.enter_sitting:
        return SITTING
    return prev


class CausalStabilizer:
    """Per-frame (live) hysteresis state machine on the standing probability.

    Feed frames in time order with `update`; it returns the label and its confidence.
    """

    def __init__(self, params: StabilityParams | None = None) -> None:
        self.params = params or StabilityParams()
        self._window: deque[tuple[float, float]] = deque()
        self._label = UNKNOWN
        self._since_s = -np.inf
        self._last_seen_s = -np.inf

    def update(self, p_standing: float, t_s: float) -> tuple[str, float]:
        """Take one frame's standing probability (NaN: no usable pose) at time ``t_s``.

        Returns
        -------
        label : str
            ``sitting``, ``standing`` or ``unknown``.
        confidence : float
            Smoothed probability of that label (0 when unknown).
        """
        prm = self.params
        if not np.isnan(p_standing):
            self._window.append((t_s, float(p_standing)))
            self._last_seen_s = t_s
        while self._window and self._window[0][0] <= t_s - prm.window_s:
            self._window.popleft()
        if t_s - self._last_seen_s > prm.lost_after_s or not self._window:
            if self._label != UNKNOWN and t_s - self._last_seen_s > prm.lost_after_s:
                self._label, self._since_s = UNKNOWN, t_s
            return self._label, (0.0 if self._label == UNKNOWN else self._confidence(0.5))
        p = float(np.mean([v for _, v in self._window]))
        new = _label_of(p, self._label, prm)
        held = t_s - self._since_s >= prm.min_dwell_s
        if new != self._label and (held or self._label == UNKNOWN):
            self._label, self._since_s = new, t_s
        return self._label, self._confidence(p)

    def _confidence(self, p: float) -> float:
        if self._label == STANDING:
            return p
        if self._label == SITTING:
            return 1.0 - p
        return 0.0


def centred_mean(values: FloatArray, t_s: FloatArray, window_s: float) -> FloatArray:
    """Mean of the non-NaN ``values`` within ``window_s/2`` of each time (NaN if none).

    Parameters
    ----------
    values, t_s : ndarray of shape (N,)
        Samples and their increasing times in seconds.
    """
    v = np.asarray(values, dtype=np.float64)
    t = np.asarray(t_s, dtype=np.float64)
    ok = ~np.isnan(v)
    csum = np.concatenate([[0.0], np.cumsum(np.where(ok, v, 0.0))])
    ccount = np.concatenate([[0], np.cumsum(ok)])
    lo = np.searchsorted(t, t - window_s / 2, side="left")
    hi = np.searchsorted(t, t + window_s / 2, side="right")
    n = ccount[hi] - ccount[lo]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > 0, (csum[hi] - csum[lo]) / np.maximum(n, 1), np.nan)


def stabilize_offline(
    p_standing: npt.ArrayLike, t_s: npt.ArrayLike, params: StabilityParams | None = None
) -> tuple[npt.NDArray[np.str_], FloatArray]:
    """Labels for a whole recording (non-causal).

    Parameters
    ----------
    p_standing : array of shape (N,)
        Per-frame standing probability, NaN where no usable pose.
    t_s : array of shape (N,)
        Increasing frame times in seconds.

    Returns
    -------
    labels : ndarray of shape (N,), str
    confidence : ndarray of shape (N,)
        Smoothed probability of the label given (0 where unknown).
    """
    prm = params or StabilityParams()
    p = np.asarray(p_standing, dtype=np.float64)
    t = np.asarray(t_s, dtype=np.float64)
    ps = centred_mean(p, t, prm.window_s)
    machine = CausalStabilizer(StabilityParams(
        enter_standing=prm.enter_standing, enter_sitting=prm.enter_sitting, window_s=1e-9,
        min_dwell_s=prm.min_dwell_s, lost_after_s=prm.lost_after_s))
    labels = np.array([machine.update(ps[i] if ~np.isnan(p[i]) else np.nan, t[i])[0]
                       for i in range(len(p))], dtype="<U8")
    _backdate_switches(labels, ps)
    conf = np.where(labels == STANDING, ps, np.where(labels == SITTING, 1.0 - ps, 0.0))
    return labels, np.nan_to_num(conf, nan=0.0)


def _backdate_switches(labels: npt.NDArray[np.str_], ps: FloatArray) -> None:
    """Move each sitting<->standing switch back to where ``ps`` crossed 0.5 (in place)."""
    for f in range(1, len(labels)):
        a, b = labels[f - 1], labels[f]
        if a == b or UNKNOWN in (a, b):
            continue
        g = f
        on_b = (lambda x: x >= 0.5) if b == STANDING else (lambda x: x < 0.5)
        while g - 1 > 0 and labels[g - 1] == a and not np.isnan(ps[g - 1]) and on_b(ps[g - 1]):
            g -= 1
        labels[g:f] = b
