"""Turning per-frame evidence into stable sitting/standing/unknown labels.

Per frame the classifier gives the standing probability ``p`` and, per posture, whether the
pose is *typical* of it (its distance to that posture's training samples; see
`classifier.evidence.posture_evidence`). The rules, shared by both modes:

* the label switches to a posture only when the smoothed ``p`` lies beyond the hysteresis
  band on that side **and** the pose is not far from that posture's samples
  (``enter_distance``), and not before the current label has been held ``min_dwell_s`` (so
  a pose unlike anything seen, e.g. a tracking glitch, never flips it);
* with no usable pose for longer than ``lost_after_s`` the label becomes ``unknown``.

Live (`CausalStabilizer`): causal moving average, switch reported when decided (small lag);
`classifier.causal.CausalLabeller` adds to it a hold on implausible poses and an earlier
switch from the body's vertical movement.
Offline (`stabilize_offline`): centred moving average; excursions shorter than
``min_run_s`` between two runs of the same label are removed; then each switch is placed in
the middle of the movement: between the last frame typical of the old posture and the first
frame typical of the new one (where the labelled transitions put it too).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field, replace

import numpy as np
import numpy.typing as npt

from classifier.movement_trigger import MovementParams
from classifier.neighbours import SITTING, STANDING, UNKNOWN
from classifier.plausibility import PlausibilityParams

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]
_INDEX = {SITTING: 0, STANDING: 1}


@dataclass(frozen=True)
class StabilityParams:
    """Settings of the state machine.

    ``enter_standing`` / ``enter_sitting``: smoothed standing probability beyond which the
    label may switch. ``window_s``: moving-average length (causal live, centred offline).
    ``min_dwell_s``: shortest time a label is held before it may change (live).
    ``min_run_s``: offline, shortest run kept between two runs of the same label.
    ``lost_after_s``: time without a usable pose before the label becomes unknown.
    ``enter_distance``: live, a posture is entered only when the pose's class distance to it
    (`classifier.evidence.posture_evidence`) is at most this (a loose gate, to keep the lag
    small). ``typical_distance``: offline, a pose at most this far from a posture is
    *typical* of it; offline a posture is entered only where typical, and a movement runs
    from the last typical frame of the old posture to the first typical of the new one.
    ``plausibility``, ``movement``: live, the glitch hold and the movement trigger
    (`classifier.causal.CausalLabeller`).
    """

    enter_standing: float = 0.7
    enter_sitting: float = 0.3
    window_s: float = 0.15
    min_dwell_s: float = 0.5
    min_run_s: float = 0.6
    lost_after_s: float = 0.5
    enter_distance: float = 3.0
    typical_distance: float = 1.2
    plausibility: PlausibilityParams = field(default_factory=PlausibilityParams)
    movement: MovementParams = field(default_factory=MovementParams)


class CausalStabilizer:
    """Per-frame (live) state machine; feed frames in time order with `update`."""

    def __init__(self, params: StabilityParams | None = None) -> None:
        self.params = params or StabilityParams()
        self._window: deque[tuple[float, float]] = deque()
        self._label = UNKNOWN
        self._since_s = -np.inf
        self._last_seen_s = -np.inf

    @property
    def label(self) -> str:
        """The label currently given."""
        return self._label

    def switch(self, label: str, t_s: float) -> bool:
        """Switch to ``label`` now if the current label has been held ``min_dwell_s`` (a
        decision taken outside, e.g. `classifier.movement_trigger`); True if switched."""
        if label == self._label or t_s - self._since_s < self.params.min_dwell_s:
            return False
        self._label, self._since_s = label, t_s
        return True

    def update(
        self, p_standing: float, t_s: float, class_distance: tuple[float, float] = (0.0, 0.0),
        hold: bool = False,
    ) -> tuple[str, float]:
        """Take one frame.

        Parameters
        ----------
        p_standing : float
            Standing probability; NaN when the frame has no usable pose.
        t_s : float
            Frame time in seconds (non-decreasing).
        class_distance : (float, float)
            Distance of the pose to sitting and to standing (0, 0 when not known).
        hold : bool, default False
            The pose is not to be trusted (`classifier.plausibility`): the person counts as
            seen but the frame is no evidence; the label is kept, confidence 0.5.

        Returns
        -------
        label : str
            ``sitting``, ``standing`` or ``unknown``.
        confidence : float
            Smoothed probability of that label (0 when unknown).
        """
        prm = self.params
        if hold:
            self._last_seen_s = t_s
            return self._label, 0.0 if self._label == UNKNOWN else 0.5
        if not np.isnan(p_standing):
            self._window.append((t_s, float(p_standing)))
            self._last_seen_s = t_s
        while self._window and self._window[0][0] <= t_s - prm.window_s:
            self._window.popleft()
        if t_s - self._last_seen_s > prm.lost_after_s:
            if self._label != UNKNOWN:
                self._label, self._since_s = UNKNOWN, t_s
            return UNKNOWN, 0.0
        if not self._window:
            return self._label, 0.0 if self._label == UNKNOWN else 0.5
        p = float(np.mean([v for _, v in self._window]))
        new = self._label
        if p >= prm.enter_standing and class_distance[1] <= prm.enter_distance:
            new = STANDING
        elif p <= prm.enter_sitting and class_distance[0] <= prm.enter_distance:
            new = SITTING
        held = t_s - self._since_s >= prm.min_dwell_s or self._label == UNKNOWN
        if new != self._label and held and not np.isnan(p_standing):
            self._label, self._since_s = new, t_s
        return self._label, _confidence(self._label, p)


def _confidence(label: str, p: float) -> float:
    if label == STANDING:
        return p
    if label == SITTING:
        return 1.0 - p
    return 0.0


def centred_mean(values: FloatArray, t_s: FloatArray, window_s: float) -> FloatArray:
    """Mean of the non-NaN ``values`` within ``window_s/2`` of each time (NaN if none).

    Parameters
    ----------
    values, t_s : ndarray of shape (N,)
        Samples and their non-decreasing times in seconds.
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


def runs(labels: npt.NDArray[np.str_]) -> list[tuple[int, int, str]]:
    """Runs of equal labels as (first, last, label), inclusive."""
    lab = np.asarray(labels)
    if lab.size == 0:
        return []
    starts = np.concatenate([[0], np.flatnonzero(lab[1:] != lab[:-1]) + 1])
    ends = np.concatenate([starts[1:] - 1, [lab.size - 1]])
    return [(int(a), int(b), str(lab[a])) for a, b in zip(starts, ends, strict=True)]


def stabilize_offline(
    p_standing: npt.ArrayLike, t_s: npt.ArrayLike, class_distance: npt.ArrayLike | None = None,
    params: StabilityParams | None = None,
) -> tuple[npt.NDArray[np.str_], FloatArray]:
    """Labels for a whole recording (non-causal).

    Parameters
    ----------
    p_standing : array of shape (N,)
        Per-frame standing probability, NaN where no usable pose.
    t_s : array of shape (N,)
        Non-decreasing frame times in seconds.
    class_distance : array of shape (N, 2), optional
        Distance of each pose to sitting (column 0) and standing (column 1); zeros (every
        pose typical) when not given.

    Returns
    -------
    labels : ndarray of shape (N,), str
    confidence : ndarray of shape (N,)
        Smoothed probability of the label given (0 where unknown).
    """
    prm = params or StabilityParams()
    p = np.asarray(p_standing, dtype=np.float64)
    t = np.asarray(t_s, dtype=np.float64)
    dist = (np.zeros((p.size, 2)) if class_distance is None
            else np.asarray(class_distance, dtype=np.float64))
    ps = centred_mean(p, t, prm.window_s)
    # Offline can afford the strict gate: a posture is entered only where it is typical.
    machine = CausalStabilizer(replace(prm, window_s=1e-9, min_dwell_s=0.0,
                                       enter_distance=prm.typical_distance))
    labels = np.array([machine.update(ps[i] if not np.isnan(p[i]) else np.nan, t[i],
                                      (float(dist[i, 0]), float(dist[i, 1])))[0]
                       for i in range(p.size)], dtype="<U8")
    _drop_short_runs(labels, t, prm.min_run_s)
    _centre_switches(labels, np.nan_to_num(dist, nan=np.inf) <= prm.typical_distance)
    conf = np.where(labels == STANDING, ps, np.where(labels == SITTING, 1.0 - ps, 0.0))
    return labels, np.nan_to_num(conf, nan=0.0)


def _drop_short_runs(labels: npt.NDArray[np.str_], t: FloatArray, min_run_s: float) -> None:
    """Relabel known runs shorter than ``min_run_s`` lying between two runs of one label."""
    changed = True
    while changed:
        changed = False
        rs = runs(labels)
        for k in range(1, len(rs) - 1):
            a, b, lab = rs[k]
            before, after = rs[k - 1][2], rs[k + 1][2]
            if lab != UNKNOWN and before == after != UNKNOWN and t[b] - t[a] < min_run_s:
                labels[a: b + 1] = before
                changed = True
                break


def _centre_switches(labels: npt.NDArray[np.str_], typ: BoolArray) -> None:
    """Put each sitting<->standing switch midway between the last frame typical of the old
    posture (within its run) and the first frame typical of the new one (within its run)."""
    rs = runs(labels)
    for k in range(1, len(rs)):
        (a0, b0, old), (a1, b1, new) = rs[k - 1], rs[k]
        if UNKNOWN in (old, new):
            continue
        before = np.flatnonzero(typ[a0: b0 + 1, _INDEX[old]])
        after = np.flatnonzero(typ[a1: b1 + 1, _INDEX[new]])
        if before.size == 0 or after.size == 0:
            continue
        s0, s1 = a0 + int(before[-1]), a1 + int(after[0])
        first_new = min(max(int(np.ceil((s0 + s1) / 2.0)), a0 + 1), b1)
        labels[a0:first_new] = old
        labels[first_new: b1 + 1] = new
