"""Stretches of a recording in which the person was not tracked, and the boundaries in them
(pure numpy).

A sensor loses a person for a moment: a Kinect at the far end of its range, a camera whose
view is blocked during the turn. The analysis fills such a stretch by straight lines
between the landmarks around it (`analysis.signals.fill_gaps`), so a boundary found in it,
or at the first frame after it (an event that happened unseen shows when tracking comes
back), is where the straight lines put it, not where the body was seen. Such a boundary is
marked ``estimated``, with a note saying which stretch, and the recording's warnings list
every stretch, so a clinician reads the times there as uncertain.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import numpy.typing as npt

from analysis.features import UNTRACKED_MIN_S
from analysis.segmentation import ESTIMATED, SEEN, Segmentation
from analysis.signals import HIPS, long_runs

FloatArray = npt.NDArray[np.float64]


def tracked(points: FloatArray) -> npt.NDArray[np.bool_]:
    """Frames (N,) of ``points`` (N, 33, 3) whose hips were seen (not NaN, as before a gap
    is filled)."""
    return np.isfinite(np.asarray(points, dtype=float)[:, list(HIPS)]).all(axis=(1, 2))


def untracked_runs(points: FloatArray, fps: float, min_s: float = UNTRACKED_MIN_S
                   ) -> list[tuple[int, int]]:
    """(first, end exclusive) frames of each stretch of at least ``min_s`` in which the
    hips are missing (not `tracked`); ``points`` (N, 33, 3) on a regular grid at ``fps``,
    NaN where missing (before any gap is filled)."""
    return long_runs(~tracked(points), max(1, round(min_s * fps)))


def mark_untracked(seg: Segmentation, untracked: list[tuple[int, int]], fps: float,
                   t0: float = 0.0) -> Segmentation:
    """``seg`` with every seen boundary inside an untracked stretch, or at the first frame
    after it, marked estimated, with a note (times from ``t0``, frames at ``fps``)."""
    if not untracked:
        return seg
    trials = []
    for t in seg.trials:
        status, notes = dict(t.status), list(t.notes)
        for name, f in t.boundaries.items():
            if f is None or status.get(name) != SEEN:
                continue
            hit = next(((a, b) for a, b in untracked if a <= f <= b), None)
            if hit is not None:
                a, b = hit
                status[name] = ESTIMATED
                notes.append(f"{name.replace('_', ' ')} falls in {(b - a) / fps:.1f} s without "
                             f"tracking ({t0 + a / fps:.2f}-{t0 + b / fps:.2f} s): it is where "
                             "the landmarks filled across it put it")
        trials.append(replace(t, status=status, notes=notes))
    return Segmentation(seg.codes, trials)


def untracked_warnings(untracked: list[tuple[int, int]], fps: float, where: str,
                       t0: float = 0.0) -> list[str]:
    """One line per untracked stretch."""
    return [f"{where}: the person was not tracked for {(b - a) / fps:.1f} s "
            f"({t0 + a / fps:.2f}-{t0 + b / fps:.2f} s); the landmarks there are filled by "
            "straight lines" for a, b in untracked]
