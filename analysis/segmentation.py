"""Segmentation of a recording into TUG trials and phases (explainable rules, pure numpy).

1. *Bouts*: runs of frames in which the pelvis is near standing height (relative to the
   leg length), short dips bridged. Each bout with sitting before it is a trial.
2. *Events*: in each bout, the detectors of `analysis.events` find where the head starts
   to move, the pelvis leaves the chair, the shoulders start and stop rotating at the turn,
   the person nears the chair again and settles in the seat.
3. *Boundaries*: per boundary, the median over its detectors of (event + offset). The
   offsets are the labelling convention, tuned on the Kinect trials
   (``scripts/evaluate_tug.py --tune``; held-out figures by cross-validation).
   Each boundary is then the median vote of the frames around it, each frame predicting
   by a linear model of the body signals how far the boundary is (`analysis.voting`,
   ``analysis/tug_voters.json``); and where it helps (chosen by cross-validation) it is
   moved towards the frame that best matches the average movement around that boundary
   (`analysis.alignment`, ``analysis/tug_templates.json``).
4. *Pauses*: inside the walks, a run of at least `Params.pause_min_s` with the pelvis
   slower than `Params.pause_speed` becomes a ``pause``.

A trial without sitting before, without a turn, or cut by the end of the recording is
marked incomplete; only the phases whose two boundaries were found are labelled, the other
frames are ``unlabelled``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
from scipy.ndimage import binary_closing, binary_opening

from analysis.alignment import Template, bout_channels, refine, shipped_templates
from analysis.events import BOUNDARIES, DETECTORS, Bout, Thresholds, detect_events
from analysis.features import TugSignals
from analysis.voting import Voter, shipped_voters, vote_all

#: Phase names; codes 0-5 are those of the labelled Kinect trials.
PHASES = ("sitting", "sit_to_stand", "walk_out", "turn", "walk_back", "turn_to_sit", "pause",
          "unlabelled")
PHASE_CODE = {name: i for i, name in enumerate(PHASES)}
#: Phase that follows each boundary.
AFTER = dict(zip(BOUNDARIES, (*PHASES[1:6], "sitting"), strict=True))

#: Offsets (seconds) added to each detector's event: the labelling convention of the 35
#: Kinect trials, ``scripts/evaluate_tug.py --tune all``. Held-out performance is measured
#: by 2-fold cross-validation (``--cv``: offsets tuned on one half, scored on the other).
DEFAULT_OFFSETS_S: dict[str, float] = {
    "head_moves": -0.133,
    "trunk_speeds_up": -0.033,
    "head_speeds_up": 0.033,
    "path_leaves_chair": 0.0,
    "height_reaches_standing": 0.2,
    "shoulders_rotate": -0.133,
    "near_turn_point": -0.233,
    "turn_point": 0.567,
    "heads_back": 0.2,
    "hips_square": 0.5,
    "near_chair": 0.033,
    "hips_rotate": -0.3,
    "body_rotates": 0.0,
    "height_settles": 0.7,
    "head_settles": 0.033,
    "trunk_settles": 0.2,
}


@dataclass(frozen=True)
class Params:
    """Segmentation settings."""

    offsets_s: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_OFFSETS_S))
    thresholds: Thresholds = field(default_factory=Thresholds)
    bridge_s: float = 1.0
    min_bout_s: float = 1.0
    min_walk_m: float = 1.0
    min_return_m: float = 0.5
    pause_speed: float = 0.15
    pause_min_s: float = 1.0
    voters: dict[str, Voter] = field(default_factory=shipped_voters)
    templates: dict[str, Template] = field(default_factory=shipped_templates)


@dataclass
class Trial:
    """One trial: boundary frames (None where not found), phases, completeness."""

    index: int
    bout: Bout
    boundaries: dict[str, int | None]
    phases: list[tuple[str, int, int]]  # (name, first frame, end frame exclusive)
    complete: bool
    problems: list[str]
    first_frame: int
    end_frame: int  # exclusive


@dataclass
class Segmentation:
    """Per-frame phase codes (see `PHASES`), shape (N,), and the trials found."""

    codes: npt.NDArray[np.int64]
    trials: list[Trial]

    @property
    def names(self) -> list[str]:
        return [PHASES[c] for c in self.codes]


def upright_mask(sig: TugSignals, params: Params) -> npt.NDArray[np.bool_]:
    """Frames in which the person stands (pelvis above the sit/stand midpoint), with dips
    shorter than ``bridge_s`` filled and blips shorter than ``min_bout_s`` removed."""
    h = sig.height_rel
    sit = np.median(h[h < 0.8]) if (h < 0.8).any() else 0.6
    stand = np.median(h[h > 0.85]) if (h > 0.85).any() else 1.0
    thr = float(np.clip((sit + stand) / 2, 0.72, 0.9))
    up = h > thr
    pad = round(params.bridge_s * sig.fps)
    up = binary_closing(np.pad(up, pad, mode="edge"), np.ones(pad)).astype(bool)[pad:-pad]
    return binary_opening(up, np.ones(max(1, round(params.min_bout_s * sig.fps))))


def _runs(mask: npt.NDArray[np.bool_]) -> list[tuple[int, int]]:
    """(first, last) index of each run of True."""
    d = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1, strict=True))


def find_bouts(sig: TugSignals, params: Params) -> list[Bout]:
    """Standing bouts with their seated baselines, chair position and turn frame."""
    n = len(sig)
    runs = _runs(upright_mask(sig, params))
    out = []
    for k, (rise, sit) in enumerate(runs):
        prev_end = runs[k - 1][1] + 1 if k else 0
        next_start = runs[k + 1][0] if k + 1 < len(runs) else n
        before = _rest_before(prev_end, rise)
        after = _rest_after(sit + 1, next_start, sig.fps)
        seat = before if before.stop > before.start else after
        chair = (float(np.median(sig.path_m[seat])) if seat.stop > seat.start
                 else float(sig.path_m[rise]))
        out.append(Bout(rise, sit, before, after, _turn_frame(sig, rise, sit, chair, params),
                        chair))
    return out


def _rest_before(start: int, rise: int) -> slice:
    if rise - start < 3:
        return slice(rise, rise)
    end = int(np.clip(rise - 60, start + 9, rise))
    return slice(max(start, end - 9), end)


def _rest_after(start: int, stop: int, fps: float) -> slice:
    if stop - start < 3:
        return slice(start, start)
    end = min(start + int(2 * fps), stop)
    return slice(max(start, end - 10), end)


def _turn_frame(sig: TugSignals, rise: int, sit: int, chair: float, params: Params) -> int:
    s0 = sig.path_m[rise:sit + 1] - chair
    r = int(np.argmax(s0))
    if s0[r] < params.min_walk_m or s0[r] - s0[r:].min() < params.min_return_m:
        return -1
    return rise + r


def combine(events: dict[str, float], params: Params, fps: float) -> dict[str, int | None]:
    """Boundary frames: per boundary, the median of (event + offset) over its detectors
    that fired; kept in trial order (each at least one frame after the previous)."""
    out: dict[str, int | None] = {}
    last = -1
    for name in BOUNDARIES:
        vals = [events[d] + params.offsets_s.get(d, 0.0) * fps
                for d in DETECTORS[name] if d in events and np.isfinite(events[d])]
        if not vals:
            out[name] = None
            continue
        frame = max(round(float(np.median(vals))), last + 1)
        out[name] = frame
        last = frame
    return out


def _trial_phases(bounds: dict[str, int | None], bout: Bout, n: int) -> list[tuple[str, int, int]]:
    """Phases between consecutive boundaries that were both found; the phase after the
    last boundary runs to the end of a recording that stops while the person is up."""
    phases = []
    known = [(name, f) for name, f in bounds.items() if f is not None]
    for (name, f), nxt in zip(known, [*known[1:], None], strict=True):
        if name == "seated":
            continue
        if nxt is not None and BOUNDARIES.index(nxt[0]) == BOUNDARIES.index(name) + 1:
            phases.append((AFTER[name], f, nxt[1]))
        elif nxt is None and bout.sit >= n - 1:
            phases.append((AFTER[name], f, n))
    return phases


def _problems(bounds: dict[str, int | None], bout: Bout, n: int) -> list[str]:
    problems = []
    if bout.rest_before.stop <= bout.rest_before.start:
        problems.append("no sitting before standing up (recording starts upright)")
    if bout.turn < 0:
        problems.append("no turn found: the person did not walk at least 1 m away and back")
    if bout.sit >= n - 1:
        problems.append("the recording ends before the person sits down again")
    missing = [b for b, f in bounds.items() if f is None]
    if missing and not problems:
        problems.append(f"boundary(ies) not found: {', '.join(missing)}")
    return problems


def _mark_pauses(codes: npt.NDArray[np.int64], sig: TugSignals, params: Params) -> None:
    """Relabel slow runs inside the walks as ``pause`` (in place)."""
    walking = np.isin(codes, (PHASE_CODE["walk_out"], PHASE_CODE["walk_back"]))
    slow = walking & (sig.speed < params.pause_speed)
    min_len = round(params.pause_min_s * sig.fps)
    for a, b in _runs(slow):
        if b - a + 1 >= min_len:
            codes[a:b + 1] = PHASE_CODE["pause"]


def segment(sig: TugSignals, params: Params | None = None) -> Segmentation:
    """Trials and per-frame phases of a recording.

    Parameters
    ----------
    sig : TugSignals
    params : Params, optional

    Returns
    -------
    Segmentation
        ``codes`` of shape (N,) (indices into `PHASES`) and the trials, complete or not.
    """
    params = params or Params()
    n = len(sig)
    codes = np.full(n, PHASE_CODE["sitting"], dtype=np.int64)
    trials = []
    for bout in find_bouts(sig, params):
        bounds = combine(detect_events(sig, bout, params.thresholds), params, sig.fps)
        if params.voters or params.templates:
            chans = bout_channels(sig, bout)
        if params.voters:
            bounds = vote_all(bounds, chans, params.voters, sig.fps)
        if params.templates:
            bounds = refine(bounds, chans, params.templates, sig.fps)
        bounds = {k: None if f is None else int(np.clip(f, 0, n)) for k, f in bounds.items()}
        phases = _trial_phases(bounds, bout, n)
        problems = _problems(bounds, bout, n)
        lo = bounds["start"] if bounds["start"] is not None else bout.rise
        hi = bounds["seated"] if bounds["seated"] is not None else (
            n if bout.sit >= n - 1 else bout.sit + 1)
        if problems:
            codes[lo:hi] = PHASE_CODE["unlabelled"]
        for name, a, b in phases:
            codes[a:b] = PHASE_CODE[name]
        trials.append(Trial(len(trials), bout, bounds, phases, not problems, problems, lo, hi))
    _mark_pauses(codes, sig, params)
    for t in trials:
        t.phases = _phases_from_codes(codes, t.first_frame, t.end_frame)
    return Segmentation(codes, trials)


def _phases_from_codes(
    codes: npt.NDArray[np.int64], lo: int, hi: int
) -> list[tuple[str, int, int]]:
    out = []
    i = lo
    while i < hi:
        j = i
        while j < hi and codes[j] == codes[i]:
            j += 1
        out.append((PHASES[codes[i]], i, j))
        i = j
    return out
