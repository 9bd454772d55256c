"""The thesis' measures of a sit/stand labelling against reference labels (pure numpy).

Reference labels per frame are ``sitting``, ``standing``, ``transition`` or ``""`` (not
labelled); predictions are ``sitting``, ``standing`` or ``unknown``.

* precision, recall, F1 with standing as positive, over frames labelled sitting or standing
  (an ``unknown`` prediction counts as not standing);
* per change direction (sit->stand, stand->sit) the delay of the predicted switch: the frame
  from which the new label is predicted (of its entries between the neighbouring labelled
  transitions, the one nearest the transition, so that flicker elsewhere is not taken for
  the switch), minus the middle of the labelled transition; a transition with no such
  frame is "missed";
* spurious changes: predicted label changes (to or from ``unknown`` too) that are neither a
  matched switch nor inside a labelled transition (its first frame to one past its last).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

SIT_TO_STAND = "sit->stand"
STAND_TO_SIT = "stand->sit"
DIRECTIONS = (SIT_TO_STAND, STAND_TO_SIT)
StrArray = npt.NDArray[np.str_]


@dataclass(frozen=True)
class Transition:
    """A run of frames labelled ``transition``: ``first``..``last`` inclusive; ``direction``
    is `SIT_TO_STAND`, `STAND_TO_SIT` or None (same posture, or unlabelled, on both sides)."""

    first: int
    last: int
    direction: str | None

    @property
    def middle(self) -> float:
        return (self.first + self.last) / 2.0


@dataclass
class Scores:
    """Frame classification counts with standing positive."""

    tp: int
    fp: int
    fn: int
    tn: int
    unknown: int

    @property
    def precision(self) -> float:
        return self.tp / (self.tp + self.fp) if self.tp + self.fp else float("nan")

    @property
    def recall(self) -> float:
        return self.tp / (self.tp + self.fn) if self.tp + self.fn else float("nan")

    @property
    def f1(self) -> float:
        d = 2 * self.tp + self.fp + self.fn
        return 2 * self.tp / d if d else float("nan")


@dataclass
class Evaluation:
    """Everything `evaluate` measures; ``delays_frames`` by direction."""

    scores: Scores
    delays_frames: dict[str, list[float]]
    missed: dict[str, int]
    spurious: int
    fps: float
    spurious_frames: list[int] = field(default_factory=list)


def find_transitions(truth: StrArray) -> list[Transition]:
    """Runs of ``transition`` in reference labels of shape (N,)."""
    t = np.asarray(truth).astype(str)
    is_tr = np.concatenate([[False], t == "transition", [False]])
    starts = np.flatnonzero(~is_tr[:-1] & is_tr[1:])
    ends = np.flatnonzero(is_tr[:-1] & ~is_tr[1:]) - 1
    out = []
    for a, b in zip(starts, ends, strict=True):
        before = t[a - 1] if a > 0 else ""
        after = t[b + 1] if b + 1 < len(t) else ""
        direction = None
        if (before, after) == ("sitting", "standing"):
            direction = SIT_TO_STAND
        elif (before, after) == ("standing", "sitting"):
            direction = STAND_TO_SIT
        out.append(Transition(int(a), int(b), direction))
    return out


def frame_scores(truth: StrArray, pred: StrArray) -> Scores:
    """Counts over frames labelled sitting or standing; arrays of shape (N,)."""
    t, p = np.asarray(truth).astype(str), np.asarray(pred).astype(str)
    scored = np.isin(t, ("sitting", "standing"))
    pos_t, pos_p = t == "standing", p == "standing"
    return Scores(
        tp=int(np.sum(scored & pos_t & pos_p)), fp=int(np.sum(scored & ~pos_t & pos_p)),
        fn=int(np.sum(scored & pos_t & ~pos_p)), tn=int(np.sum(scored & ~pos_t & ~pos_p)),
        unknown=int(np.sum(scored & (p == "unknown"))),
    )


def _switch_frame(pred: StrArray, target: str, lo: int, hi: int, middle: float) -> int | None:
    """The frame in [lo, hi] where ``pred`` becomes ``target`` nearest to ``middle`` (other
    entries are flicker and count as spurious)."""
    f = np.arange(max(lo, 1), hi + 1)
    entries = f[(pred[f] == target) & (pred[f - 1] != target)]
    if entries.size == 0:
        return None
    return int(entries[np.argmin(np.abs(entries - middle))])


def evaluate(truth: npt.ArrayLike, pred: npt.ArrayLike, fps: float,
             middles: Mapping[int, float] | None = None) -> Evaluation:
    """Score predicted labels against reference labels.

    Parameters
    ----------
    truth : array of shape (N,), str
        Reference per frame: sitting | standing | transition | "" (unlabelled).
    pred : array of shape (N,), str
        Prediction per frame: sitting | standing | unknown.
    fps : float
        Frame rate, to give delays in seconds.
    middles : mapping of int to float, optional
        Reference instant (frame) of each transition, keyed by the transition's first frame,
        to measure delays from instead of the labelled middle (e.g. the body's own movement
        middle, `classifier.movement.pelvis_middles`); transitions it leaves out are not
        timed (but their switches are still matched, so they are not spurious).
    """
    t, p = np.asarray(truth).astype(str), np.asarray(pred).astype(str)
    if t.shape != p.shape or t.ndim != 1:
        raise ValueError(f"truth and pred must be (N,) arrays, got {t.shape} and {p.shape}")
    if not fps > 0:
        raise ValueError(f"fps must be positive, got {fps}")
    trans = find_transitions(t)
    delays: dict[str, list[float]] = {d: [] for d in DIRECTIONS}
    missed = dict.fromkeys(DIRECTIONS, 0)
    allowed = np.zeros(len(p) + 1, dtype=bool)
    for k, tr in enumerate(trans):
        allowed[tr.first: tr.last + 2] = True
        if tr.direction is None:
            continue
        lo = trans[k - 1].last + 1 if k > 0 else 0
        hi = trans[k + 1].first - 1 if k + 1 < len(trans) else len(p) - 1
        target = "standing" if tr.direction == SIT_TO_STAND else "sitting"
        f = _switch_frame(p, target, lo, hi, tr.middle)
        if f is None:
            missed[tr.direction] += 1
            continue
        allowed[f] = True
        if middles is None:
            delays[tr.direction].append(f - tr.middle)
        elif tr.first in middles:
            delays[tr.direction].append(f - middles[tr.first])
    changes = np.flatnonzero(p[1:] != p[:-1]) + 1
    spurious = [int(f) for f in changes if not allowed[f]]
    return Evaluation(frame_scores(t, p), delays, missed, len(spurious), float(fps), spurious)


def delay_stats(delays: list[float]) -> tuple[float, float, float, float]:
    """(min, max, mean, sd) of delays; sd with n-1 (0 for one value); NaN when empty."""
    if not delays:
        return (np.nan,) * 4
    d = np.asarray(delays, dtype=np.float64)
    sd = float(np.std(d, ddof=1)) if d.size > 1 else 0.0
    return float(d.min()), float(d.max()), float(d.mean()), sd


def format_report(ev: Evaluation, title: str = "") -> str:
    """The thesis' tables as text."""
    s = ev.scores
    lines = [title] if title else []
    lines += [
        f"frames scored {s.tp + s.fp + s.fn + s.tn} (standing {s.tp + s.fn}, sitting "
        f"{s.fp + s.tn}); predicted unknown {s.unknown}",
        "precision  recall  F1      (standing positive, transition frames excluded)",
        f"{s.precision:9.3f}  {s.recall:6.3f}  {s.f1:6.3f}",
        f"{'direction':<11}{'n':>3}{'missed':>7}  {'min':>6}{'max':>6}{'mean':>7}{'sd':>6}"
        f"  frames | {'min':>6}{'max':>6}{'mean':>7}{'sd':>6}  seconds",
    ]
    for d in DIRECTIONS:
        st = delay_stats(ev.delays_frames[d])
        sec = [v / ev.fps for v in st]
        lines.append(
            f"{d:<11}{len(ev.delays_frames[d]):>3}{ev.missed[d]:>7}  "
            f"{st[0]:6.1f}{st[1]:6.1f}{st[2]:7.2f}{st[3]:6.2f}  frames | "
            f"{sec[0]:6.2f}{sec[1]:6.2f}{sec[2]:7.3f}{sec[3]:6.3f}  seconds")
    lines.append(f"spurious label changes: {ev.spurious}")
    return "\n".join(lines)


def combine(evaluations: list[Evaluation]) -> Evaluation:
    """Pool the evaluations of several recordings (same fps): counts summed, delays joined."""
    if not evaluations:
        raise ValueError("nothing to combine")
    sc = Scores(*(sum(getattr(e.scores, k) for e in evaluations)
                  for k in ("tp", "fp", "fn", "tn", "unknown")))
    delays = {d: [x for e in evaluations for x in e.delays_frames[d]] for d in DIRECTIONS}
    missed = {d: sum(e.missed[d] for e in evaluations) for d in DIRECTIONS}
    return Evaluation(sc, delays, missed, sum(e.spurious for e in evaluations),
                      evaluations[0].fps)
