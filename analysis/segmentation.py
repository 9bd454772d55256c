"""Segmentation of a recording into TUG trials and phases (explainable rules, pure numpy).

Works on a recording in the model's terms (`analysis.canonical`: at the model's frame rate,
levelled, stops set aside, at the reference tempo):

1. *Bouts*: runs of frames in which the pelvis is near standing height (relative to the
   leg length), dips shorter than `Params.bridge_s` bridged, and dips that are no sitting
   (away from the seat, and shorter than `Params.far_dip_s` or never down near the seat's
   height, `Params.far_dip_rel`) bridged too. Each bout is
   one trial.
2. *Events*: in each bout, the detectors of `analysis.events` find where the head and the
   arms start to move, the pelvis leaves the chair, the shoulders start and stop rotating
   at the turn, the person nears the chair again and settles in the seat.
3. *Boundaries*: per boundary, the mean over its detectors of (event + offset) (the
   median for the start); the offsets are the labelling convention
   (`analysis.model.TugModel.offsets_s`). The boundaries between the sit-to-stand and the
   turn to sit are then the median vote of the frames around them, each predicting by a
   linear model of the body signals how far the boundary is (`analysis.voting`); the start
   and seated, whose events include the arms', are not voted (where the lines and limbs
   are noise, all six are, and the start and seated take their events' median).
4. *Edges*: a trial whose rise began before the recording (less than `Params.min_rest_s`
   of sitting before it and no onset found) starts at the first frame; one still upright
   at the end of the recording is seated at its end. Such boundaries are *estimated*, not
   seen, and the trial's total time is a lower bound.

A trial without a turn, or whose boundaries were not all found, is marked incomplete; only
the phases whose two boundaries were found are labelled, the other frames ``unlabelled``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
from scipy.ndimage import binary_closing, binary_opening

from analysis.channels import bout_channels, without_lines
from analysis.events import (
    BOUNDARIES,
    DETECTORS,
    HEAD_ONSET_DETECTORS,
    LIMB_DETECTORS,
    LINE_DETECTORS,
    Bout,
    Thresholds,
    detect_events,
)
from analysis.features import TugSignals
from analysis.model import TugModel
from analysis.pauses import upright_threshold
from analysis.signals import runs
from analysis.voting import vote_all

#: Phase names; codes 0-5 are those of the labelled Kinect trials.
PHASES = ("sitting", "sit_to_stand", "walk_out", "turn", "walk_back", "turn_to_sit", "pause",
          "unlabelled")
PHASE_CODE = {name: i for i, name in enumerate(PHASES)}
#: Phase that follows each boundary.
AFTER = dict(zip(BOUNDARIES, (*PHASES[1:6], "sitting"), strict=True))
#: How a boundary was placed: found in the data, put at the edge of the recording (or found
#: with too little of the recording around it to be sure), or not found.
SEEN, ESTIMATED, MISSING = "seen", "estimated", "missing"


@dataclass(frozen=True)
class Params:
    """Segmentation settings (physical units and seconds)."""

    thresholds: Thresholds = field(default_factory=Thresholds)
    bridge_s: float = 1.0
    far_dip_s: float = 3.0
    far_from_seat_m: float = 1.0
    #: A dip away from the seat whose lowest tenth stays above this fraction of the way from
    #: the seated height to the upright threshold is no sitting either, however long (a
    #: patient who stops at the far end for longer than ``far_dip_s`` while the sensor loses
    #: the legs or the vertical is a few degrees off: the pelvis reads low, never seated).
    far_dip_rel: float = 0.5
    min_bout_s: float = 1.0
    min_walk_m: float = 1.0
    min_return_m: float = 0.5
    #: Sitting recorded before a start for it to count as seen (with less and no onset found
    #: in it, the start is the recording's first frame).
    min_rest_s: float = 0.5
    #: Sitting recorded after a seated boundary for it to count as seen.
    min_rest_after_s: float = 0.3
    #: Seated baseline: a window this long, ending this long before the rise at most.
    rest_window_s: float = 0.3
    rest_lead_s: float = 2.0
    #: A seat lower than that baseline by this much of the standing pelvis height (13 cm of
    #: an adult's 0.9 m) is the seat, and the baseline a pause above it.
    lower_seat_rel: float = 0.15
    #: A turn (or the turn to sit) found starting this little before a stop starts after it,
    snap_to_stop_s: float = 0.5
    #: unless the body had already turned this far about the vertical by the stop (the
    #: shoulder-turn onset's 10 deg): then the turn began before the stop, which is part of
    #: it (a freeze in the turn).
    snap_max_turn_deg: float = 10.0

#: Boundaries that start a turn: a stop just after one of them ends the walk before it.
TURN_ONSETS = ("turn_start", "approach")


@dataclass
class Trial:
    """One trial: boundary frames (None where not found), phases, completeness.

    ``complete`` when every boundary was found (seen or estimated) and nothing went wrong;
    ``problems`` say why a trial gives no result (no turn, boundaries missing inside the
    recording); ``status`` says per boundary whether it was `SEEN`, `ESTIMATED` or
    `MISSING`; ``notes`` why a boundary is estimated or missing at an edge.
    """

    index: int
    bout: Bout
    boundaries: dict[str, int | None]
    phases: list[tuple[str, int, int]]  # (name, first frame, end frame exclusive)
    complete: bool
    problems: list[str]
    first_frame: int
    end_frame: int  # exclusive
    status: dict[str, str] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    #: The start is the recording's first frame (the rise began before it) or seated its
    #: last (the person sat down after it): the total time is a lower bound.
    cut_by_recording: bool = False

    @property
    def has_total(self) -> bool:
        """True when the trial gives a total time: nothing wrong, start and seated found."""
        return not self.problems and None not in (self.boundaries["start"],
                                                   self.boundaries["seated"])

    def incomplete_because(self) -> list[str]:
        """Why the trial is not complete, one phrase each (empty when it is): its
        ``problems``, else the boundaries not found before the first one found and those
        the recording ends before (a recording that stops mid-trial has no problem, but a
        reader of "INCOMPLETE" needs to know what is missing)."""
        if self.complete:
            return []
        if self.problems:
            return list(self.problems)
        found = [b for b in BOUNDARIES if self.boundaries.get(b) is not None]
        first = BOUNDARIES.index(found[0]) if found else len(BOUNDARIES)
        before = [b for b in BOUNDARIES[:first] if self.boundaries.get(b) is None]
        after = [b for b in BOUNDARIES[first:] if self.boundaries.get(b) is None]
        out = []
        if before:
            out.append("not found: " + ", ".join(b.replace("_", " ") for b in before))
        if after:
            out.append("not reached before the recording ends: "
                       + ", ".join(b.replace("_", " ") for b in after))
        return out

    @property
    def total_is_lower_bound(self) -> bool:
        """True when the recording cuts the trial (see ``cut_by_recording``)."""
        return self.cut_by_recording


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
    shorter than ``bridge_s`` filled, dips away from the first seat (by ``far_from_seat_m``)
    shorter than ``far_dip_s`` or shallower than ``far_dip_rel`` of the way down to it
    filled (a sensor that loses the legs at the far end of the walkway is no sitting down),
    and blips shorter than ``min_bout_s`` removed."""
    h = sig.height_rel
    threshold = upright_threshold(h)
    up = h > threshold
    pad = max(1, round(params.bridge_s * sig.fps))
    up = binary_closing(np.pad(up, pad, mode="edge"), np.ones(pad)).astype(bool)[pad:-pad]
    low = [slice(a, b) for a, b in runs(~up) if b - a >= 3]
    first_seat = float(np.median(sig.path_m[low[0]])) if low else float(sig.path_m[0])
    seated = float(np.median(h[low[0]])) if low else threshold
    shallow_above = seated + params.far_dip_rel * (threshold - seated)
    for a, b in runs(~up):
        if a == 0 or b == len(up):
            continue
        away = abs(float(np.median(sig.path_m[a:b])) - first_seat) > params.far_from_seat_m
        shallow = float(np.nanpercentile(h[a:b], 10)) > shallow_above
        if away and ((b - a) / sig.fps < params.far_dip_s or shallow):
            up[a:b] = True
    return binary_opening(up, np.ones(max(1, round(params.min_bout_s * sig.fps))))


def find_bouts(sig: TugSignals, params: Params) -> list[Bout]:
    """Standing bouts with their seated baselines, chair position and turn frame."""
    n = len(sig)
    spans = [(a, b - 1) for a, b in runs(upright_mask(sig, params))]
    out = []
    for k, (rise, sit) in enumerate(spans):
        prev_end = spans[k - 1][1] + 1 if k else 0
        next_start = spans[k + 1][0] if k + 1 < len(spans) else n
        before = _rest_before(prev_end, rise, sig.fps, params)
        after = _rest_after(sit + 1, next_start, sig, params)
        seat = before if before.stop > before.start else after
        chair = (float(np.median(sig.path_m[seat])) if seat.stop > seat.start
                 else float(sig.path_m[rise]))
        out.append(Bout(rise, sit, before, after, _turn_frame(sig, rise, sit, chair, params),
                        chair))
    return out


def _rest_before(start: int, rise: int, fps: float, params: Params) -> slice:
    """The seated baseline before a rise: ``rest_window_s`` ending ``rest_lead_s`` before it
    (or as early as the sitting allows); empty when under 0.1 s of sitting was recorded."""
    if (rise - start) / fps < 0.1:
        return slice(rise, rise)
    win = max(1, round(params.rest_window_s * fps))
    end = int(np.clip(rise - round(params.rest_lead_s * fps), start + win, rise))
    return slice(max(start, end - win), end)


def _rest_after(start: int, stop: int, sig: TugSignals, params: Params) -> slice:
    """The seated baseline after a bout: a ``rest_window_s`` window at most ``rest_lead_s``
    after it, or, where the pelvis later rests lower by more than ``lower_seat_rel`` of its
    standing height (a pause half way down, then the seat), the lowest such window before
    the next bout; empty when under 0.1 s of sitting was recorded."""
    fps = sig.fps
    if (stop - start) / fps < 0.1:
        return slice(start, start)
    end = min(start + round(params.rest_lead_s * fps), stop)
    usual = slice(max(start, end - round(params.rest_window_s * fps)), end)
    win = usual.stop - usual.start
    h = sig.height_rel[start:stop]
    if not np.isfinite(h).all():
        return usual
    c = np.concatenate([[0.0], np.cumsum(h)]) / win
    means = c[win:] - c[:-win]
    lo = int(np.argmin(means))
    if means[lo] < means[usual.start - start] - params.lower_seat_rel:
        return slice(start + lo, start + lo + win)
    return usual


def _turn_frame(sig: TugSignals, rise: int, sit: int, chair: float, params: Params) -> int:
    s0 = sig.path_m[rise:sit + 1] - chair
    r = int(np.argmax(s0))
    if s0[r] < params.min_walk_m or s0[r] - s0[r:].min() < params.min_return_m:
        return -1
    return rise + r


#: The boundaries whose events are combined by their median, which one event moved by a
#: change to the recording does not move: the start, one end of the total time. (Its
#: events are the head's and the arms' onsets. The seated boundary's
#: four settle at different moments and their mean, held out, errs 0.126 s on the dev
#: trials against 0.144 s for their median.)
ROBUST_BOUNDARIES = ("start",)
#: The same where the lines and the limbs are noise (`boundaries` without ``lines``): then
#: the seated's three events are the pelvis, head and trunk settling, and the start's the
#: head's and trunk's onsets, and both take their median.
ROBUST_WITHOUT_LINES = ("start", "seated")


def combine(events: dict[str, float], offsets_s: dict[str, float], fps: float,
            robust: tuple[str, ...] = ROBUST_BOUNDARIES) -> dict[str, int | None]:
    """Boundary frames: per boundary, the mean of (event + offset) over its detectors
    that fired, their median for the ``robust`` ones (`ROBUST_BOUNDARIES`, or
    `ROBUST_WITHOUT_LINES`); kept in trial order (each at least one frame after the
    previous).

    The detectors of a boundary scatter alike about its labelled frame (0.10-0.19 s mean
    error each on the dev trials), so their mean scatters less than their median: held
    out, 94.59 -> 94.72 % of frames on the dev trials unchanged. But one event that a
    change to the recording moves (a left/right swap, dropped frames, a stop) moves the
    mean with it: with the mean at the start (then of three head and trunk events), the
    total time moved by up to 0.5 s in such families, against 0.17-0.2 s with their
    median."""
    out: dict[str, int | None] = {}
    last = -1
    for name in BOUNDARIES:
        vals = [events[d] + offsets_s.get(d, 0.0) * fps
                for d in DETECTORS[name] if d in events and np.isfinite(events[d])]
        if not vals:
            out[name] = None
            continue
        mid = np.median(vals) if name in robust else np.mean(vals)
        frame = max(round(float(mid)), last + 1)
        out[name] = frame
        last = frame
    return out


def boundaries(sig: TugSignals, bout: Bout, model: TugModel, params: Params,
               lines: bool = True) -> dict[str, int | None]:
    """The boundary frames of one bout: rules, offsets and voters (None where not found).
    Each event is first put back where rates over the training trials' window would have
    found it (`analysis.model.TugModel.window_shift`). With ``lines`` the head's onset found
    again (`analysis.events.HEAD_ONSET_DETECTORS`) is left out and the start and seated are
    not voted. Without (the shoulder and hip lines' orientations are noise,
    `analysis.events.lines_reliable`) the detectors made of them and of the limbs are left
    out, the start and seated take their median, and the voters fitted without the line
    channels vote every boundary."""
    found = detect_events(sig, bout, params.thresholds)
    left_out = HEAD_ONSET_DETECTORS if lines else LINE_DETECTORS | LIMB_DETECTORS
    found = {d: f for d, f in found.items() if d not in left_out}
    events = model.shift_events(found, sig.rate_window_s)
    bounds = combine(events, model.offsets_s, sig.fps,
                     ROBUST_BOUNDARIES if lines else ROBUST_WITHOUT_LINES)
    if lines and model.voters:
        bounds = vote_all(bounds, bout_channels(sig, bout), model.voters, sig.fps)
    elif not lines and model.voters_without_lines:
        bounds = vote_all(bounds, without_lines(bout_channels(sig, bout)),
                          model.voters_without_lines, sig.fps)
    n = len(sig)
    return {k: None if f is None else int(np.clip(f, 0, n)) for k, f in bounds.items()}


def _levels(sig: TugSignals) -> tuple[float, float]:
    """The recording's sitting and standing levels of the relative pelvis height (medians
    of the frames below 0.8 and above 0.85)."""
    h = sig.height_rel[np.isfinite(sig.height_rel)]
    sit = float(np.median(h[h < 0.8])) if (h < 0.8).any() else 0.6
    stand = float(np.median(h[h > 0.85])) if (h > 0.85).any() else 1.0
    return sit, stand


def _edges(bounds: dict[str, int | None], bout: Bout, first: bool, last: bool,
           sig: TugSignals, params: Params, tempo: float
           ) -> tuple[dict[str, int | None], dict[str, str], list[str], bool, bool]:
    """Boundaries at the recording's edges, and the status of every boundary.

    The first trial starts at the recording's first frame when the recording holds no
    sitting before the rise (it began mid-rise, or with the person already up, who then
    is standing from that frame too), or no rise onset in the sitting it holds (the
    person was leaning into the rise already); a start found with less than
    ``min_rest_s`` of sitting before it is estimated. The last trial is seated at the
    recording's end when the recording ends before the person sits (the boundaries not
    reached are missing), or with less than ``min_rest_after_s`` of sitting and no seated
    boundary in it; a seated boundary found with less than ``min_rest_after_s`` recorded
    after it is estimated. Returns the boundaries, their status, notes, whether the
    recording cuts the trial at either end (the total time is then a lower bound) and
    whether it ends before the trial does. Durations are the recording's own: canonical
    seconds times ``tempo``.
    """
    n, fps = len(sig), sig.fps / tempo
    status = {k: SEEN if f is not None else MISSING for k, f in bounds.items()}
    notes = []
    sit, stand = _levels(sig)
    h = sig.height_rel
    sitting = h < sit + 0.25 * (stand - sit)
    start = bounds["start"]
    first_cut = False
    if first:
        seated_s = sitting[:bout.rise if start is None else start].sum() / fps
        if seated_s < 0.2 or start is None:
            bounds["start"], status["start"], first_cut = 0, ESTIMATED, True
            if seated_s < 0.2 and bout.rise == 0 and h[0] >= stand - 0.1 * (stand - sit):
                bounds["standing"], status["standing"] = 0, ESTIMATED
                notes.append("the recording starts with the person already up: the start "
                             "and standing are its first frame")
            else:
                how = ("while the person is rising" if seated_s < 0.2 else
                       f"with {seated_s:.1f} s of sitting and no rise onset in it (the person "
                       "was moving already)")
                notes.append(f"the recording starts {how}: the start is its first frame")
        elif start is not None and seated_s < params.min_rest_s:
            status["start"] = ESTIMATED
            notes.append(f"only {seated_s:.1f} s of sitting before the rise: it may have begun "
                         "before the recording")
    seated = bounds["seated"]
    cut = False
    if last:
        after_s = sitting[bout.sit + 1 if seated is None else seated:].sum() / fps
        if seated is None and after_s < params.min_rest_after_s:
            bounds["seated"], status["seated"], cut = n, ESTIMATED, True
            notes.append("the recording ends before the person is seated: seated is its last "
                         "frame")
        elif seated is not None and after_s < params.min_rest_after_s:
            status["seated"] = ESTIMATED
            notes.append(f"only {after_s:.1f} s recorded after sitting down: the person may "
                         "not have settled")
    return bounds, status, notes, first_cut or cut, cut


def _trial_phases(bounds: dict[str, int | None], n: int) -> list[tuple[str, int, int]]:
    """Phases between consecutive boundaries that were both found; when the recording ends
    before the trial (seated at its end), the phase after the last boundary found runs to
    the end."""
    phases = []
    known = [(name, f) for name, f in bounds.items() if f is not None]
    for (name, f), nxt in zip(known, [*known[1:], None], strict=True):
        if name == "seated" or nxt is None or nxt[1] <= f:
            continue
        if BOUNDARIES.index(nxt[0]) == BOUNDARIES.index(name) + 1 or (
                nxt[0] == "seated" and nxt[1] >= n):
            phases.append((AFTER[name], f, min(nxt[1], n)))
    return phases


def _problems(bounds: dict[str, int | None], bout: Bout, cut: bool) -> list[str]:
    """Why a trial gives no result: no turn, or boundaries missing inside the recording
    (those the recording ends before are not problems)."""
    if bout.turn < 0 and not cut:
        return ["no turn found: the person did not walk at least 1 m away and back"]
    if cut:
        return []
    missing = [b for b, f in bounds.items() if f is None]
    return [f"boundary(ies) not found: {', '.join(missing)}"] if missing else []


def after_stops(bounds: dict[str, int | None], stops: Sequence[int], sig: TugSignals,
                params: Params, bout: Bout, lines: bool = True) -> dict[str, int | None]:
    """Turn onsets (`TURN_ONSETS`) found less than ``snap_to_stop_s`` before the frame at
    which a stop was set aside moved to that frame: a person who stops at the end of a walk
    and then turns has not started turning before the stop (their small deceleration is
    part of the walk). Not where the body had turned ``snap_max_turn_deg`` from the onset
    by the stop: then the turn had begun, and the stop is a freeze within it.

    Without ``lines`` (the shoulder and hip lines are noise: one camera, most pairs) the
    body's turning cannot be read, so it is not checked, and the turn is found from the
    walking path alone: 0.3 m before the farthest point (``turn_point_before_m``). A
    patient who stops within that much of the farthest point of ``bout`` reaches it
    before stopping, however long before, so a turn found before such a stop also starts
    after it. (On the dev trials three times as slow with a 6.5 s stop before the turn,
    seen by the pair, two turns started 7.4 and 8.4 s early without this.)"""
    out = dict(bounds)
    reach = params.snap_to_stop_s * sig.fps
    for name in TURN_ONSETS:
        f = out.get(name)
        if f is None:
            continue
        later = [j for j in stops if 0 < j - f <= reach]
        if not lines and name == "turn_start" and bout.turn > f:
            near = sig.path_m[bout.turn] - params.thresholds.turn_point_before_m
            later += [j for j in stops if f < j <= bout.turn and sig.path_m[j - 1] > near]
        if not later:
            continue
        stop = min(later)
        if not lines or abs(sig.rotation_deg[min(stop, len(sig)) - 1]
                            - sig.rotation_deg[f]) < params.snap_max_turn_deg:
            out[name] = stop
    return out


def segment(sig: TugSignals, model: TugModel, params: Params | None = None,
            stops: Sequence[int] = (), tempo: float = 1.0, lines: bool = True
            ) -> Segmentation:
    """Trials and per-frame phases of a recording in the model's terms.

    Parameters
    ----------
    sig : TugSignals
        Signals of the recording at ``model.fps`` (`analysis.canonical`).
    model : TugModel
    params : Params, optional
    stops : sequence of int
        Frames at which stops were set aside (`analysis.canonical.Canonical.stops`).
    tempo : float
        Seconds of the recording per second of ``sig`` (`analysis.canonical.Canonical.tempo`),
        for the sitting time recorded around a trial.
    lines : bool
        Whether the shoulder and hip lines' orientations are trusted (`boundaries`).

    Returns
    -------
    Segmentation
        ``codes`` of shape (N,) (indices into `PHASES`) and the trials, complete or not.
    """
    params = params or Params()
    n = len(sig)
    codes = np.full(n, PHASE_CODE["sitting"], dtype=np.int64)
    trials = []
    bouts = find_bouts(sig, params)
    for k, bout in enumerate(bouts):
        found = after_stops(boundaries(sig, bout, model, params, lines), stops, sig, params,
                            bout, lines)
        bounds, status, notes, cut_any, cut = _edges(found, bout, k == 0, k == len(bouts) - 1,
                                                     sig, params, tempo)
        phases = _trial_phases(bounds, n)
        problems = _problems(bounds, bout, cut)
        if cut and bout.turn < 0:
            notes.append("the recording ends before the turn")
        lo = bounds["start"] if bounds["start"] is not None else bout.rise
        hi = bounds["seated"] if bounds["seated"] is not None else (
            n if bout.sit >= n - 1 else bout.sit + 1)
        if problems:
            codes[lo:hi] = PHASE_CODE["unlabelled"]
        for name, a, b in phases:
            codes[a:b] = PHASE_CODE[name]
        complete = not problems and all(f is not None for f in bounds.values())
        trials.append(Trial(len(trials), bout, bounds, phases, complete, problems, lo, hi,
                            status, notes, cut_any))
    return Segmentation(codes, trials)


def phases_from_codes(codes: npt.NDArray[np.int64], lo: int, hi: int
                      ) -> list[tuple[str, int, int]]:
    """Runs of one phase code in ``codes[lo:hi]`` as (name, first, end exclusive)."""
    out = []
    i = lo
    while i < hi:
        j = i
        while j < hi and codes[j] == codes[i]:
            j += 1
        out.append((PHASES[codes[i]], i, j))
        i = j
    return out
