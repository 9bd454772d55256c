"""A recording in the model's terms, and the way back (pure numpy).

The phases are found on a *canonical* copy of the recording, so that the learned parts of
the segmentation (fitted on trials at one frame rate, sensor angle and tempo, with no stops)
meet recordings like the ones they were fitted on:

1. the recording is already on the model's regular time grid (`analysis.timebase`) and
   levelled (`analysis.vertical`);
2. *stops are set aside*: the frames of every pause (`analysis.pauses`) are taken out, so
   that a stop of any length before the turn is neither part of the walk's timing nor of
   the turn (for a patient much slower than the trials, the stops are found again with
   the rule at their tempo, `analysis.pauses.PauseRule.at_tempo`);
3. *the tempo is normalised*: what is left is played faster or slower by the recording's
   tempo factor (`analysis.tempo`) and resampled at the model's rate, so that a patient
   twice as slow as the training trials moves like them; a rise, turn or sitting down much
   slower or faster than the rest is played at its own tempo (`local_rate`), and once the
   phases are found, again within its phase as found (`phase_windows`, `over_phases`).

`Canonical` maps canonical frames back to grid frames: a boundary goes to the first grid
frame at or after it, pauses get the ``pause`` phase.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import numpy.typing as npt

from analysis.events import Bout
from analysis.features import TugSignals, compute_signals
from analysis.model import WINDOW_BOUNDARIES, TugModel
from analysis.pauses import PauseRule, find_pauses
from analysis.segmentation import (
    PHASE_CODE,
    Params,
    Segmentation,
    find_bouts,
    phases_from_codes,
)
from analysis.signals import jitter_m, rate_noise
from analysis.tempo import TEMPO_RANGE, Span, durations_of, movement_spans, tempo_factor
from analysis.timebase import regrid
from analysis.tracking import tracked

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
#: A movement's phase found in the recording: (movement name, first and last kept frame).
Phase = tuple[str, int, int]


@dataclass(frozen=True)
class Canonical:
    """A recording in the model's terms.

    Attributes
    ----------
    points : ndarray of shape (M, 33, 3), canonical frames at ``fps``.
    fps : the model's frame rate (also that of the grid).
    kept : ndarray of shape (K,), the grid frames kept (not in a pause), increasing.
    pauses : ndarray of shape (F,), bool, the grid frames in a pause.
    tempo : how many times slower than the model's reference the person moves (the kept
        frames were played that many times faster).
    jitter_m : the landmarks' noise in the recorded frames (`analysis.signals.jitter_m`;
        resampling at another tempo smooths it, so the canonical signals take this one).
    rate : ndarray of shape (K,), the tempo of each kept frame where a movement is played
        at its own (`local_rate`); None: ``tempo`` throughout.
    own_tempo : the movements played at their own tempo, with it.
    spans : the movements timed in the kept frames (`analysis.tempo.movement_spans`), from
        which the tempo and the own tempi were found.
    """

    points: FloatArray
    fps: float
    kept: IntArray
    pauses: npt.NDArray[np.bool_]
    tempo: float
    jitter_m: float = 0.0
    rate: FloatArray | None = None
    own_tempo: dict[str, float] = field(default_factory=dict)
    spans: list[Span] = field(default_factory=list)

    @property
    def grid_frames(self) -> int:
        return len(self.pauses)

    def _position(self) -> FloatArray:
        """Fractional canonical frame of each kept grid frame (increasing); shape (K,)."""
        return canonical_positions(len(self.kept), self.tempo, self.rate)

    def _kept_canonical(self) -> IntArray:
        """Canonical frame of each kept grid frame (non-decreasing); shape (K,)."""
        return np.clip(np.floor(self._position() + 0.5).astype(np.int64), 0,
                       len(self.points) - 1)

    def kept_of(self, frame: int) -> int:
        """The first kept frame (index into ``kept``) whose canonical frame is at or after
        ``frame``; ``len(kept)`` for a frame past the last."""
        return int(np.searchsorted(self._kept_canonical(), frame, side="left"))

    def grid_of(self, frame: int) -> int:
        """The first grid frame whose canonical frame is at or after ``frame`` (a
        boundary); the grid's length for a boundary at the end."""
        k = self.kept_of(frame)
        return self.grid_frames if k >= len(self.kept) else int(self.kept[k])

    @property
    def stops(self) -> list[int]:
        """Canonical frames at which a stop was set aside: the frame after the last one
        before it (`grid_of` of it is the first grid frame after the stop)."""
        starts = np.flatnonzero(np.diff(self.pauses.astype(np.int8)) == 1) + 1
        k = np.searchsorted(self.kept, starts) - 1
        c = self._kept_canonical()
        return sorted({int(c[j]) + 1 for j in k if 0 <= j < len(self.kept) - 1})

    def canonical_of_grid(self) -> IntArray:
        """Per grid frame, its canonical frame (-1 in pauses); shape (F,)."""
        out = np.full(self.grid_frames, -1, dtype=np.int64)
        out[self.kept] = self._kept_canonical()
        return out

    def labels(self, grid_labels: npt.ArrayLike) -> IntArray:
        """Labels of the grid frames (F,) carried to the canonical frames (M,)."""
        lab = np.asarray(grid_labels)
        m = np.arange(len(self.points))
        k = (m * self.tempo if self.rate is None else
             np.interp(m, self._position(), np.arange(len(self.kept))))
        return lab[self.kept[np.clip(np.round(k).astype(np.int64), 0, len(self.kept) - 1)]]

    def to_grid(self, seg: Segmentation, sig: TugSignals) -> Segmentation:
        """A segmentation of the canonical frames carried back to the grid, whose signals
        are ``sig``: boundaries to the first grid frame at or after them, pause frames
        ``pause``, each trial's phases read from the codes."""
        of = self.canonical_of_grid()
        codes = np.where(of >= 0, seg.codes[np.maximum(of, 0)], PHASE_CODE["pause"])
        trials = []
        for t in seg.trials:
            bounds = {k: None if f is None else self.grid_of(f) for k, f in t.boundaries.items()}
            lo, hi = self.grid_of(t.first_frame), self.grid_of(t.end_frame)
            bout = self._bout(t.bout, sig)
            trials.append(replace(t, boundaries=bounds, bout=bout, first_frame=lo, end_frame=hi,
                                  phases=phases_from_codes(codes, lo, hi)))
        return Segmentation(codes.astype(np.int64), trials)

    def _bout(self, b: Bout, sig: TugSignals) -> Bout:
        def span(s: slice) -> slice:
            a, z = self.grid_of(s.start), self.grid_of(s.stop)
            return slice(a, max(a, z))

        rise, sit = self.grid_of(b.rise), max(self.grid_of(b.sit + 1) - 1, 0)
        before, after = span(b.rest_before), span(b.rest_after)
        seat = before if before.stop > before.start else after
        chair = float(np.median(sig.path_m[seat])) if seat.stop > seat.start \
            else float(sig.path_m[min(rise, len(sig) - 1)])
        turn = self.grid_of(b.turn) if b.turn >= 0 else -1
        return Bout(rise, sit, before, after, turn, chair)


def set_aside_pauses(grid_points: FloatArray, up: FloatArray, fps: float, where: str = "input",
                     pause_rule: PauseRule | None = None
                     ) -> tuple[TugSignals, IntArray, npt.NDArray[np.bool_]]:
    """The recording's signals, the grid frames kept and the pause frames (F,)."""
    sig = compute_signals(grid_points, up, fps, where)
    pauses = find_pauses(sig, pause_rule)
    kept = np.flatnonzero(~pauses)
    if len(kept) < 2:
        kept = np.arange(len(grid_points))
        pauses = np.zeros(len(grid_points), dtype=bool)
    return sig, kept, pauses


def canonical_positions(n: int, tempo: float, rate: FloatArray | None) -> FloatArray:
    """Fractional canonical frame of each of ``n`` kept frames: played ``tempo`` times
    faster, or ``rate[k]`` times faster from kept frame ``k`` to the next."""
    if rate is None:
        return np.arange(n) / tempo
    return np.concatenate([[0.0], np.cumsum(1.0 / np.asarray(rate, float)[:-1])])


#: A rise, a turn or a sitting down is played at its own tempo when that differs from the
#: recording's by more than this factor (the labelled dev trials' rises lie within 0.66-1.33
#: of their trial's tempo, their turns within 0.69-1.44, their sitting downs within
#: 0.62-1.51); the playback speed changes over `RAMP_S`.
OWN_TEMPO_RATIO, RAMP_S = 1.5, 0.3


def local_rate(n: int, fps: float, spans: list[Span],
               reference_s: dict[str, float], tempo: float,
               windows: dict[str, tuple[float, float]],
               whole: npt.NDArray[np.bool_] | None = None,
               phases: Sequence[Phase] = ()
               ) -> tuple[FloatArray | None, dict[str, float]]:
    """The tempo of each of ``n`` kept frames (None where it is ``tempo`` throughout), and
    the own tempo of each movement played at it.

    A movement of ``spans`` (`analysis.tempo.movement_spans`) with a window (the rise, the
    turn and the sitting down, `analysis.model.WINDOWED`) whose own tempo (its frames
    moving over the reference's duration, within `analysis.tempo.TEMPO_RANGE`: a still
    moment does not count) differs from ``tempo`` by more than `OWN_TEMPO_RATIO` either way
    is played at its own tempo, over its window: ``windows[name]`` = (before, after) in
    durations of the movement (the labelled boundaries' distances from it,
    `analysis.model.TugModel.tempo_windows`). A patient slow to rise but not to walk then
    meets the voters and offsets with a rise of the training trials' tempo, and the walk
    with the walk's. A movement with frames not ``whole`` (N,) keeps the recording's tempo
    (`uninterrupted`: its timing would be that of the straight lines across a gap in
    tracking, or include slowing into and out of a stop). A movement inside one of
    ``phases`` (its phase found in a first pass, `phase_windows`) is played at its own
    tempo only where that phase and the learnt window overlap.
    """
    log_rate = np.full(n, np.log(tempo))
    own_tempo: dict[str, float] = {}
    for span in spans:
        name, a, b, moving = span
        if name not in windows or name not in reference_s:
            continue
        d = b - a
        own = float(np.clip(moving / fps / reference_s[name], *TEMPO_RANGE))
        if abs(np.log(own / tempo)) <= np.log(OWN_TEMPO_RATIO):
            continue
        if whole is not None and not runs_on(span, whole):
            continue
        before, after = windows[name]
        first, last = a - before * d, b + after * d
        for m, p, q in phases:
            if m == name and p <= b and q >= a:
                first, last = max(first, p), min(last, q)
                break
        lo, hi = max(0, int(np.floor(first))), min(n, int(np.ceil(last)))
        log_rate[lo:hi] = np.log(own)
        own_tempo.setdefault(name, own)
    if not own_tempo:
        return None, {}
    k = max(1, round(RAMP_S * fps)) | 1
    padded = np.pad(log_rate, k // 2, mode="edge")
    return np.exp(np.convolve(padded, np.ones(k) / k, mode="valid")), own_tempo


def uninterrupted(grid_points: FloatArray, kept: IntArray) -> npt.NDArray[np.bool_]:
    """Per kept frame (K,), whether the recording runs on through it: False where the hips
    were not seen (`analysis.tracking.tracked`: filled across a gap in tracking) and at the
    first frame after a stop set aside."""
    whole = tracked(grid_points[kept])
    whole[1:] &= np.diff(kept) == 1
    return whole


def runs_on(span: Span, whole: npt.NDArray[np.bool_]) -> bool:
    """Whether the recording runs on (`uninterrupted`) through a movement's frames."""
    _, a, b, _ = span
    return bool(whole[max(0, int(np.floor(a))):int(np.ceil(b)) + 1].all())


def with_tempo(grid_points: FloatArray, kept: IntArray, pauses: npt.NDArray[np.bool_],
               tempo: float, fps: float, rate: FloatArray | None = None) -> Canonical:
    """The kept frames played ``tempo`` times faster (or ``rate`` (K,) times, frame by
    frame), resampled at ``fps``."""
    compressed = grid_points[kept]
    points = compressed
    if rate is not None:
        points, _ = regrid(compressed, canonical_positions(len(compressed), tempo, rate) / fps,
                           fps)
    elif abs(tempo - 1.0) > 1e-6:
        points, _ = regrid(compressed, np.arange(len(compressed)) / (fps * tempo), fps)
    return Canonical(points, fps, kept, pauses, tempo, jitter_m(compressed), rate)


def canonicalize(grid_points: FloatArray, up: FloatArray, model: TugModel,
                 where: str = "input", params: Params | None = None,
                 pause_rule: PauseRule | None = None) -> tuple[Canonical, TugSignals]:
    """The canonical copy of a recording, and the signals of the recording itself.

    Parameters
    ----------
    grid_points : ndarray of shape (F, 33, 3)
        The recording on the model's grid (``model.fps``), metres, NaN where missing.
    up : ndarray of shape (3,)
        Its vertical.
    model : TugModel
        Gives the frame rate and the reference tempo (none: the tempo is left as it is).
    """
    fps = model.fps
    rule = pause_rule or PauseRule()
    sig, kept, pauses = set_aside_pauses(grid_points, up, fps, where, rule)
    if not model.tempo_reference_s:
        return at_model_tempo(grid_points, kept, pauses, [], model), sig
    spans = compressed_spans(grid_points[kept], up, fps, where, params)
    tempo = tempo_factor(durations_of(spans, fps), model.tempo_reference_s)
    slow = rule.at_tempo(tempo, rate_noise(sig.jitter_m, fps, sig.rate_window_s))
    if slow != rule:  # a slow patient's stops, judged on their own scale
        sig, kept, pauses = set_aside_pauses(grid_points, up, fps, where, slow)
        spans = compressed_spans(grid_points[kept], up, fps, where, params)
    return at_model_tempo(grid_points, kept, pauses, spans, model), sig


def at_model_tempo(grid_points: FloatArray, kept: IntArray, pauses: npt.NDArray[np.bool_],
                   spans: list[Span], model: TugModel, phases: Sequence[Phase] = ()
                   ) -> Canonical:
    """The kept frames of a recording played at the model's reference tempo: the tempo
    factor of its movements ``spans`` (found with the pauses set aside), and the own tempo
    of a rise, turn or sitting down far from it (`local_rate`); a model without a reference
    leaves the tempo as it is. A rise or sitting down interrupted by a stop or a gap in
    tracking (not `runs_on`) is left out of the tempo factor: its duration holds the
    slowing into and out of the stop, or the straight lines across the gap. (The time
    upright holds every stop's slowing down and speeding up again; over a trial's 8 s
    that is little.) A turn played at its own tempo, slower than the trial's, is counted
    in the time upright at the trial's tempo (`upright_at_tempo`), and the tempo found
    again. ``phases``: see `local_rate`."""
    fps = model.fps
    whole = uninterrupted(grid_points, kept)
    timed = [s for s in spans if s[0] == "bout" or runs_on(s, whole)]
    tempo = tempo_factor(durations_of(timed, fps), model.tempo_reference_s)
    rate, own = local_rate(len(kept), fps, spans, model.tempo_reference_s, tempo,
                           model.tempo_windows, whole, phases)
    if own.get("turn", 0.0) > tempo:
        timed = upright_at_tempo(timed, spans, "turn", own["turn"], tempo)
        tempo = tempo_factor(durations_of(timed, fps), model.tempo_reference_s)
        rate, own = local_rate(len(kept), fps, spans, model.tempo_reference_s, tempo,
                               model.tempo_windows, whole, phases)
    return replace(with_tempo(grid_points, kept, pauses, tempo, fps, rate), own_tempo=own,
                   spans=spans)


def phase_windows(canon: Canonical, seg: Segmentation) -> list[Phase]:
    """Per trial of ``seg`` (found on ``canon``), the phase of each movement played at its
    own tempo (the rise from the start to standing, the turn, the sitting down from the
    approach to seated: `analysis.model.WINDOW_BOUNDARIES`) in kept frames; the phases
    whose two boundaries were found."""
    out = []
    for trial in seg.trials:
        for name, (first, second) in WINDOW_BOUNDARIES.items():
            a, b = trial.boundaries.get(first), trial.boundaries.get(second)
            if name in canon.own_tempo and a is not None and b is not None:
                out.append((name, canon.kept_of(a), canon.kept_of(b)))
    return out


def over_phases(grid_points: FloatArray, canon: Canonical, phases: Sequence[Phase],
                model: TugModel) -> Canonical:
    """``canon`` played again with each movement of its own tempo at that tempo only within
    its phase found in a first pass (`phase_windows`) as well as the window learnt.

    The window is where the labelled trials' boundaries lie around the movement, a median:
    the phase of a patient slow to rise but quick to walk off (or slow to turn and quick to
    walk back) may end sooner. Played past its end, the first steps of the walk run several
    times too fast, and the voters (fitted on trials of one tempo) read the walk as begun:
    with the rise 0.4x as fast, standing came 0.26 s early on average, 0.11 s by its rules
    alone. The phase found only trims the window, never widens it: where the first pass
    found the phase wrong (one camera's noisy shoulder line timed some turns as lasting a
    quarter of the labelled trials' turn, the tempo's bound), playing all of it at that
    tempo cost one camera 0.23 points of frame accuracy."""
    return at_model_tempo(grid_points, canon.kept, canon.pauses, canon.spans, model, phases)


def upright_at_tempo(timed: list[Span], spans: list[Span], name: str, own: float,
                     tempo: float) -> list[Span]:
    """``timed`` with each time upright (``bout``) shortened to what it would last if its
    movement ``name`` of ``spans``, played at its own tempo ``own``, moved at ``tempo``.

    A turn much slower than the rest of the trial is played at its own tempo
    (`local_rate`); but its seconds are in the time upright too, which then reads the
    whole trial as slower than it is, and the rise and the walks were played too fast (the
    dev trials with only the turn 0.4x as fast read 1.01 -> 1.16 times slower, median).
    Only the movement's frames inside the bout count."""
    out = []
    for s in timed:
        if s[0] == "bout":
            _, a, b, moving = s
            inside = sum(max(0.0, min(b, z) - max(a, f)) for m, f, z, _ in spans if m == name)
            cut = inside * (1.0 - tempo / own)
            s = ("bout", a, b - cut, moving - cut)
        out.append(s)
    return out


def compressed_spans(points: FloatArray, up: FloatArray, fps: float, where: str = "input",
                     params: Params | None = None) -> list[Span]:
    """Movements timed (`analysis.tempo.movement_spans`) in a recording whose pauses are set
    aside."""
    sig = compute_signals(points, up, fps, where)
    return movement_spans(sig, find_bouts(sig, params or Params()))
