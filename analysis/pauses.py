"""Standing stops: where the person stands still during a trial (pure numpy).

A *pause* is a run of frames, at least `PauseRule.min_s` long, in which the person is
upright (pelvis above the sitting-standing midpoint, see `upright_threshold`), the pelvis
moves slower than ``speed_m_s`` (over the floor and up or down) and the body turns slower
than ``rotation_deg_s`` about the vertical; a moment of motion of at most ``max_break_s``
inside it, upright (a shift of weight, or the landmarks' noise in the rates), does not end
it. A stop of any length before the turn, in the middle
of a walk or in front of the chair is a pause and never part of the phase around it: the
segmentation sets pauses aside (`analysis.canonical`) and finds the phases in what is left.

Standing still is judged on the person's own scale: someone who moves more than
`SLOW_TEMPO` times slower than the labelled trials (the tempo of `analysis.tempo`) turns in
place and starts and ends each walk that much slower too; at a fourth of the trials' pace
the pelvis stays under 0.1 m/s for over a second in most turns. So for them the speed limit
is ``speed_m_s`` times `SLOW_TEMPO` / tempo (`PauseRule.at_tempo`), though never under
twice the speed noise of the landmarks' jitter.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from itertools import pairwise

import numpy as np
import numpy.typing as npt

from analysis.features import TugSignals

BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True)
class PauseRule:
    """What counts as standing still (physical units): slower than ``speed_m_s`` and
    ``rotation_deg_s`` for at least ``min_s``, moments of at most ``max_break_s`` above
    either inside the stop not ending it."""

    speed_m_s: float = 0.1
    rotation_deg_s: float = 15.0
    min_s: float = 1.0
    max_break_s: float = 0.3

    def at_tempo(self, tempo: float, noise_m_s: float) -> PauseRule:
        """The rule for a person ``tempo`` times slower than the labelled trials: above
        `SLOW_TEMPO`, ``speed_m_s`` times `SLOW_TEMPO` / ``tempo``, at least twice
        ``noise_m_s`` (the rates' noise, `analysis.signals.rate_noise`); otherwise this
        rule."""
        if tempo <= SLOW_TEMPO:
            return self
        return replace(self, speed_m_s=max(self.speed_m_s * SLOW_TEMPO / tempo,
                                           2.0 * noise_m_s))


#: Above this tempo (times slower than the labelled trials; theirs lie within 0.73-1.41),
#: the pause's speed limit is scaled down with the tempo (`PauseRule.at_tempo`).
SLOW_TEMPO = 1.5


def upright_threshold(height_rel: npt.NDArray[np.float64]) -> float:
    """Relative pelvis height halfway between the recording's sitting and standing levels
    (medians of the frames below 0.8 and above 0.85), kept within 0.72-0.9."""
    h = height_rel[np.isfinite(height_rel)]
    sit = float(np.median(h[h < 0.8])) if (h < 0.8).any() else 0.6
    stand = float(np.median(h[h > 0.85])) if (h > 0.85).any() else 1.0
    return float(np.clip((sit + stand) / 2, 0.72, 0.9))


def runs(mask: BoolArray) -> list[tuple[int, int]]:
    """(first, end exclusive) of each run of True."""
    d = np.diff(np.concatenate([[0], np.asarray(mask, dtype=np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist(),
                    strict=True))


def find_pauses(sig: TugSignals, rule: PauseRule | None = None) -> BoolArray:
    """Frames of the recording that belong to a pause; shape (N,).

    Parameters
    ----------
    sig : TugSignals
    rule : PauseRule, optional
    """
    rule = rule or PauseRule()
    upright = sig.height_rel > upright_threshold(sig.height_rel)
    speed = np.hypot(sig.speed, sig.rate(sig.height_m))
    still = upright & (speed < rule.speed_m_s) & (sig.rotation_rate_deg_s < rule.rotation_deg_s)
    spans = runs(still)
    for (_, end), (nxt, _) in pairwise(spans):
        if (nxt - end) / sig.fps <= rule.max_break_s and upright[end:nxt].all():
            still[end:nxt] = True
    out = np.zeros(len(sig), dtype=bool)
    for a, b in runs(still):
        if (b - a) / sig.fps >= rule.min_s:
            out[a:b] = True
    return out
