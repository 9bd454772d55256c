"""Scoring predicted TUG phases against labelled trials, and fitting the detector offsets.

Labels use the codes of `analysis.segmentation.PHASES` 0-5 (those of the Kinect TST-TUG
data: 0 sitting, 1 sit-to-stand, 2 walk out, 3 turn, 4 walk back, 5 turn and sit down).
A predicted ``pause`` is scored as the walk it interrupts: the walk before it when there
is one, else the phase after it (a pause between standing up and walking counts as walk
out). ``unlabelled`` frames always count as wrong. Pure numpy.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from analysis.events import BOUNDARIES
from analysis.segmentation import PHASE_CODE, PHASES

IntArray = npt.NDArray[np.int64]
WALKS = (PHASE_CODE["walk_out"], PHASE_CODE["walk_back"])


def map_for_scoring(codes: npt.ArrayLike) -> IntArray:
    """Phase codes with ``pause`` replaced by the walk it interrupts, ``unlabelled`` -1."""
    c = np.asarray(codes, dtype=np.int64).copy()
    pause, unl = PHASE_CODE["pause"], PHASE_CODE["unlabelled"]
    i = 0
    while i < len(c):
        if c[i] != pause:
            i += 1
            continue
        j = i
        while j < len(c) and c[j] == pause:
            j += 1
        before = c[i - 1] if i > 0 else -1
        after = c[j] if j < len(c) else -1
        c[i:j] = before if before in WALKS else (after if after in WALKS else before)
        i = j
    c[c == unl] = -1
    return c


def transitions(codes: IntArray) -> list[tuple[int, int, int]]:
    """(frame, phase before, phase after) of every change of code."""
    idx = np.flatnonzero(np.diff(codes)) + 1
    return [(int(f), int(codes[f - 1]), int(codes[f])) for f in idx]


@dataclass
class Score:
    """Pooled scores over trials.

    ``trial_frames`` and ``trial_correct`` are the frames and the frames right of each
    trial, in the order scored (``frames`` and ``correct`` their sums); ``frame_accuracy``
    over all frames; ``phase_accuracy`` per true phase name (fraction of its frames
    predicted right); ``transition_errors_s`` per boundary name, signed errors (prediction
    minus label) of the transitions found; ``missed`` counts labelled transitions with no
    predicted counterpart.
    """

    phase_frames: dict[str, int]
    phase_correct: dict[str, int]
    transition_errors_s: dict[str, list[float]]
    missed: int = 0
    trial_frames: list[int] = field(default_factory=list)
    trial_correct: list[int] = field(default_factory=list)

    @property
    def frames(self) -> int:
        return sum(self.trial_frames)

    @property
    def correct(self) -> int:
        return sum(self.trial_correct)

    @property
    def frame_accuracy(self) -> float:
        return self.correct / self.frames if self.frames else float("nan")

    @property
    def phase_accuracy(self) -> dict[str, float]:
        return {k: self.phase_correct[k] / v for k, v in self.phase_frames.items() if v}

    def accuracy_interval(self, level: float = 0.95, draws: int = 4000, seed: int = 0
                          ) -> tuple[float, float]:
        """Bootstrap interval of `frame_accuracy` over trials: the trials are drawn with
        replacement ``draws`` times and the pooled accuracy of each draw taken; the
        interval holds the middle ``level`` of them. It says how far the accuracy could
        move on another set of as many trials of the same kind (frames within a trial
        are not independent, so trials, not frames, are resampled)."""
        n = len(self.trial_frames)
        if not n:
            return float("nan"), float("nan")
        frames = np.asarray(self.trial_frames, float)
        correct = np.asarray(self.trial_correct, float)
        pick = np.random.default_rng(seed).integers(0, n, size=(draws, n))
        acc = correct[pick].sum(axis=1) / frames[pick].sum(axis=1)
        tail = 50.0 * (1.0 - level)
        lo, hi = np.percentile(acc, [tail, 100.0 - tail])
        return float(lo), float(hi)

    def abs_errors(self) -> npt.NDArray[np.float64]:
        return np.abs(np.concatenate([np.asarray(v, float) for v in
                                      self.transition_errors_s.values()] + [np.zeros(0)]))


def _boundary_name(before: int, after: int) -> str | None:
    pairs = {(0, 1): 0, (1, 2): 1, (2, 3): 2, (3, 4): 3, (4, 5): 4, (5, 0): 5}
    k = pairs.get((before, after))
    return None if k is None else BOUNDARIES[k]


def score(predicted: Sequence[npt.ArrayLike], labels: Sequence[npt.ArrayLike],
          fps: float, times: Sequence[npt.ArrayLike] | None = None) -> Score:
    """Score predicted code sequences against labelled ones (same lengths, per trial).

    Parameters
    ----------
    predicted, labels : sequences of arrays of shape (N_i,)
        Phase codes per frame, one array per trial.
    fps : float
        Frame rate, for the transition errors in seconds.
    times : sequence of arrays of shape (N_i,), optional
        Time of each frame, seconds (rows of a recording that dropped frames or runs at
        another rate); the transition errors are then differences of these times.
    """
    if len(predicted) != len(labels):
        raise ValueError(f"{len(predicted)} predictions for {len(labels)} labelled trials")
    s = Score({p: 0 for p in PHASES[:6]}, {p: 0 for p in PHASES[:6]},
              {b: [] for b in BOUNDARIES})
    for k, (pred, lab) in enumerate(zip(predicted, labels, strict=True)):
        p, t = map_for_scoring(pred), np.asarray(lab, dtype=np.int64)
        when = (np.arange(len(t)) / fps if times is None
                else np.asarray(times[k], dtype=float))
        if p.shape != t.shape:
            raise ValueError(f"prediction of {len(p)} frames for a trial of {len(t)}")
        s.trial_frames.append(len(t))
        s.trial_correct.append(int((p == t).sum()))
        for code in range(6):
            sel = t == code
            s.phase_frames[PHASES[code]] += int(sel.sum())
            s.phase_correct[PHASES[code]] += int((p[sel] == code).sum())
        pred_tr = transitions(p)
        for f, a, b in transitions(t):
            name = _boundary_name(a, b)
            cands = [pf for pf, pa, pb in pred_tr if (pa, pb) == (a, b)]
            if name is None:
                continue
            if not cands:
                s.missed += 1
                continue
            near = min(cands, key=lambda x: abs(x - f))
            s.transition_errors_s[name].append(float(when[near] - when[f]))
    return s


def boundary_frames(labels: npt.ArrayLike) -> dict[str, int]:
    """Boundary name (see `analysis.events.BOUNDARIES`) to the first frame after it, for
    the transitions of a labelled trial (shape (N,)) that follow the phase order."""
    t = np.asarray(labels, dtype=np.int64)
    out = {}
    for f, a, b in transitions(t):
        name = _boundary_name(a, b)
        if name is not None:
            out[name] = f
    return out


def tune_offsets(events: Sequence[dict[str, float]], labels: Sequence[npt.ArrayLike],
                 detectors: dict[str, tuple[str, ...]], fps: float) -> dict[str, float]:
    """Offset (seconds) of each detector: the median of (labelled boundary - event).

    Parameters
    ----------
    events : per trial, detector name to event frame (see `analysis.events.detect_events`).
    labels : per trial, label codes of shape (N_i,), one complete trial each.
    detectors : boundary name to its detector names.
    """
    diffs: dict[str, list[float]] = {d: [] for names in detectors.values() for d in names}
    for ev, lab in zip(events, labels, strict=True):
        truth = boundary_frames(lab)
        for boundary, names in detectors.items():
            if boundary not in truth:
                continue
            for d in names:
                if d in ev and np.isfinite(ev[d]):
                    diffs[d].append(truth[boundary] - ev[d])
    return {d: round(float(np.median(v)) / fps, 3) if v else 0.0 for d, v in diffs.items()}


@dataclass(frozen=True)
class EventAgreement:
    """How a boundary's events agree with its labels and with each other, held out.

    Attributes
    ----------
    detectors : the detector names, in order.
    held_out_s : per detector, the mean |error| (seconds) of its event shifted by the
        median offset of the other trials, over the trials it fired in.
    fired : per detector, the number of trials it fired in.
    correlation : ndarray of shape (D, D), the correlation of the detectors' errors over
        the trials in which all fired (NaN with under three such trials).
    combined_s : the mean |error| of the shifted events' ``"mean"`` and ``"median"`` per
        trial (their offsets from the other trials), over the trials with any event.
    """

    detectors: tuple[str, ...]
    held_out_s: tuple[float, ...]
    fired: tuple[int, ...]
    correlation: npt.NDArray[np.float64]
    combined_s: dict[str, float]


def event_agreement(residuals: dict[str, Sequence[float]]) -> EventAgreement:
    """`EventAgreement` of one boundary from each detector's per-trial residual (seconds,
    labelled boundary minus event, NaN where it did not fire; the same trials in the same
    order for every detector). Each trial's offsets come from the other trials only
    (leave one trial out), so nothing is scored on what it was fitted on. Two detectors
    whose errors correlate near 1 are one event found twice: their mean is no better than
    either."""
    names = tuple(residuals)
    r = np.array([np.asarray(residuals[d], dtype=float) for d in names])
    if r.ndim != 2:
        raise ValueError("every detector needs one residual per trial")
    n = r.shape[1]
    shifted = np.full(r.shape, np.nan)  # each trial's error once shifted by the others' offset
    for j in range(n):
        others = np.delete(r, j, axis=1)
        for k in range(len(names)):
            if np.isfinite(r[k, j]) and np.isfinite(others[k]).any():
                shifted[k, j] = r[k, j] - np.nanmedian(others[k])
    held = tuple(float(np.nanmean(np.abs(s))) if np.isfinite(s).any() else float("nan")
                 for s in shifted)
    fired = tuple(int(np.isfinite(x).sum()) for x in r)
    both = np.isfinite(r).all(axis=0)
    corr = (np.corrcoef(r[:, both]) if both.sum() >= 3 and len(names) > 1
            else np.full((len(names), len(names)), np.nan))
    corr = np.atleast_2d(corr)
    anyfired = np.isfinite(shifted).any(axis=0)
    with np.errstate(all="ignore"):
        combined = {"mean": float(np.mean(np.abs(np.nanmean(shifted[:, anyfired], axis=0)))),
                    "median": float(np.mean(np.abs(np.nanmedian(shifted[:, anyfired],
                                                                axis=0))))}
    return EventAgreement(names, held, fired, corr, combined)
