"""How fast a person moves, compared with the trials a model was fitted on (pure numpy).

Patients take 7 to 40 s for a TUG. The boundaries' learned parts (detector offsets, voters)
are in seconds of a typical trial; a patient twice as slow takes twice as long over each
movement, and labellers' conventions stretch with it. So each recording's *tempo* is
measured on three movements (pauses set aside):

=====  ====================================================================================
rise   the pelvis going from 20 % to 80 % of the way from its seated to its standing height
sit    the pelvis going from 80 % to 20 % of the way down to its seated height
bout   the time the pelvis is up (above the sitting-standing midpoint): the whole trial
       from the rise to the sitting down, over the standard 3 m walkway
=====  ====================================================================================

Crossings are interpolated between frames. The tempo factor is the median of
(duration / the model's reference duration) over the movements found (geometric: the
median of the log ratios), kept within 1/4 - 6; `analysis.canonical` plays the recording
that much faster or slower before the phases are found. (The turn is not part of it: on
the dev trials its timing, from the walking velocity reversing, varied tenfold between
trials of a similar tempo.)

Each movement found is also a *span* (name, first and last fractional frames, frames
moving), from which `analysis.canonical.local_rate` plays a rise, a turn or a sitting
down much slower or faster than the rest of the recording at its own tempo. The turn is
timed for that alone (`OWN_ONLY`), from the shoulder line starting to rotate to the walk
back reaching 0.3 m/s (`analysis.events`: ``shoulders_rotate`` to ``heads_back``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from analysis.events import Bout, detect_events
from analysis.features import TugSignals

FloatArray = npt.NDArray[np.float64]
#: One movement timed: (name, first frame, last frame, frames moving), see `movement_spans`.
Span = tuple[str, float, float, float]

#: The movements timed for the recording's tempo.
MOVEMENTS = ("rise", "sit", "bout")
#: Movements timed only for their own tempo (`analysis.canonical.local_rate`): the turn,
#: from the shoulder line starting to rotate to the walk back (`analysis.events`).
OWN_ONLY = ("turn",)
#: Fractions of the height change between which the rise and the sitting down are timed.
LOW, HIGH = 0.2, 0.8
#: Bounds of the tempo factor (a 40 s TUG is about five times as slow as the dev trials).
TEMPO_RANGE = (0.25, 6.0)


def _crossing(x: FloatArray, level: float, start: int, step: int, stop: int) -> float:
    """Fractional index where ``x`` first crosses ``level`` walking from ``start`` by
    ``step`` (towards ``stop``, exclusive), starting on the side it is on at ``start``;
    NaN when it does not."""
    below = x[start] < level
    i = start
    while (i + step < stop if step > 0 else i + step > stop) and 0 <= i + step < len(x):
        j = i + step
        if (x[j] < level) != below:
            d = x[j] - x[i]
            frac = (level - x[i]) / d if d != 0 else 0.0
            return i + step * float(np.clip(frac, 0.0, 1.0))
        i = j
    return float("nan")


def _span(sig: TugSignals, b: Bout, rest: slice) -> tuple[float, float] | None:
    """(seated level, standing minus seated) of the relative pelvis height around a bout,
    the seated level from ``rest``; None without a seated baseline or a rise."""
    if rest.stop <= rest.start:
        return None
    h = sig.height_rel
    seated = float(np.median(h[rest]))
    span = float(np.percentile(h[b.rise:b.sit + 1], 75)) - seated
    return (seated, span) if span > 0.05 else None


def _rise(sig: TugSignals, b: Bout) -> tuple[float, float] | None:
    levels = _span(sig, b, b.rest_before)
    if levels is None:
        return None
    seated, span = levels
    h = sig.height_rel
    hi = _crossing(h, seated + HIGH * span, b.rest_before.start, 1, b.sit + 1)
    if np.isnan(hi):
        return None
    lo = _crossing(h, seated + LOW * span, int(hi), -1, b.rest_before.start - 1)
    return None if np.isnan(lo) else (lo, hi)


def _sit(sig: TugSignals, b: Bout) -> tuple[float, float] | None:
    levels = _span(sig, b, b.rest_after)
    if levels is None:
        return None
    seated, span = levels
    h = sig.height_rel
    lo = _crossing(h, seated + LOW * span, b.sit, 1, b.rest_after.stop)
    if np.isnan(lo):
        return None
    hi = _crossing(h, seated + HIGH * span, int(np.ceil(lo)), -1, b.rise - 1)
    return None if np.isnan(hi) else (hi, lo)


def _bout(sig: TugSignals, b: Bout) -> tuple[float, float]:
    return float(b.rise), float(b.sit + 1)


def _turn(sig: TugSignals, b: Bout) -> tuple[float, float] | None:
    if b.turn < 0:
        return None
    ev = detect_events(sig, b)
    a, z = ev.get("shoulders_rotate", np.nan), ev.get("heads_back", np.nan)
    return (float(a), float(z)) if np.isfinite(a) and np.isfinite(z) else None


#: Within a rise or a sitting down, the pelvis is still (a hold, not slowness) while its
#: vertical speed is below this (m/s; a rise of the dev trials peaks at 0.5-1 m/s, one four
#: times as slow still moves faster than this between 20 % and 80 % of the way).
STILL_M_S = 0.05


def movement_spans(sig: TugSignals, bouts: Sequence[Bout]) -> list[Span]:
    """Every movement of `MOVEMENTS` and `OWN_ONLY` timed in the bouts: (name, first, last
    fractional frames, frames moving), in time order, each lasting more than nothing.
    *Frames moving* leave out the frames of the rise or the sitting down in which the
    pelvis is still (vertical speed below `STILL_M_S`: a hold half way is not slowness);
    for the others, none are left out."""
    out = []
    rate = np.abs(sig.rate(sig.height_m))
    for b in bouts:
        for name, fn in (("rise", _rise), ("sit", _sit), ("bout", _bout), ("turn", _turn)):
            span = fn(sig, b)
            if span is None or span[1] <= span[0]:
                continue
            moving = span[1] - span[0]
            if name in ("rise", "sit"):
                inside = rate[int(np.ceil(span[0])):int(np.floor(span[1])) + 1]
                moving -= float(np.count_nonzero(inside < STILL_M_S))
            out.append((name, *span, max(moving, 1.0)))
    return out


def movement_durations(sig: TugSignals, bouts: Sequence[Bout]) -> dict[str, float]:
    """Median duration (seconds) of each movement of `MOVEMENTS` and `OWN_ONLY` over the
    bouts in which it was timed; movements timed in none are left out."""
    return durations_of(movement_spans(sig, bouts), sig.fps)


def durations_of(spans: Sequence[Span], fps: float) -> dict[str, float]:
    """Median duration (seconds) per movement name of `movement_spans`."""
    found: dict[str, list[float]] = {}
    for name, a, b, _ in spans:
        found.setdefault(name, []).append((b - a) / fps)
    return {m: float(np.median(v)) for m, v in found.items() if v}


def tempo_factor(durations: dict[str, float], reference_s: dict[str, float]) -> float:
    """How many times slower than the reference a recording moves (geometric median of the
    duration ratios, within `TEMPO_RANGE`); 1 when nothing can be compared."""
    ratios = [d / reference_s[m] for m, d in durations.items()
              if m in reference_s and m in MOVEMENTS]
    if not ratios:
        return 1.0
    return float(np.clip(np.exp(np.median(np.log(ratios))), *TEMPO_RANGE))
