"""Standing stops: where the person stands still during a trial (pure numpy).

A *pause* is a run of frames, at least `PauseRule.min_s` long, in which the person is
upright (pelvis above the sitting-standing midpoint, see `upright_threshold`), the pelvis
moves slower than ``speed_m_s`` (over the floor and up or down) and the body turns slower
than ``rotation_deg_s`` about the vertical; a moment of motion of at most ``max_break_s``
inside it, upright (a shift of weight, or the landmarks' noise in the rates), does not end
it, nor does one of at most ``max_sway_s`` in which the pelvis stays within ``sway_m`` of
where it stood and the body within ``sway_deg`` of the way it faced (a sway, or landmarks
whose noise wanders: their rates rise for a while, their positions do not go anywhere). A
stop of any length before the turn, in the middle
of a walk or in front of the chair is a pause and never part of the phase around it: the
segmentation sets pauses aside (`analysis.canonical`) and finds the phases in what is left.

Standing still is judged on the person's own scale: someone who moves more than
`SLOW_TEMPO` times slower than the labelled trials (the tempo of `analysis.tempo`) turns in
place and starts and ends each walk that much slower too; at a fourth of the trials' pace
the pelvis stays under 0.1 m/s for over a second in most turns. So for them the speed limit
is ``speed_m_s`` times `SLOW_TEMPO` / tempo (`PauseRule.at_tempo`), though never under
twice the speed noise of the landmarks' jitter; and the rates it reads are taken over
windows tempo / `SLOW_TEMPO` times as long as the signals' own: their movements last that
much longer, so the longer window loses none of them, and it averages the landmarks' noise
over more frames. (With the dev trials played three times as slow, a 6.5 s stop before the
turn and 1 cm of noise wandering over 0.3 s, the limit at their tempo, about 0.04 m/s, was
crossed by the noise alone every second or two; the stop fell apart into pieces, and the
turn started in a gap between two of them, up to 5.6 s early.)
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from itertools import pairwise

import numpy as np
import numpy.typing as npt

from analysis.features import VELOCITY_WINDOW_S, TugSignals
from analysis.signals import derivative, runs

BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True)
class PauseRule:
    """What counts as standing still (physical units): slower than ``speed_m_s`` and
    ``rotation_deg_s`` for at least ``min_s``, moments of at most ``max_break_s`` above
    either inside the stop not ending it, nor moments of at most ``max_sway_s`` that stay
    within ``sway_m`` and ``sway_deg`` of where the stop stood; the rates over windows
    ``window_scale`` times the signals' own."""

    speed_m_s: float = 0.1
    rotation_deg_s: float = 15.0
    min_s: float = 1.0
    max_break_s: float = 0.3
    max_sway_s: float = 1.0
    sway_m: float = 0.1
    sway_deg: float = 10.0
    window_scale: float = 1.0

    def at_tempo(self, tempo: float, noise_m_s: float) -> PauseRule:
        """The rule for a person ``tempo`` times slower than the labelled trials: above
        `SLOW_TEMPO`, ``speed_m_s`` times `SLOW_TEMPO` / ``tempo``, at least twice
        ``noise_m_s`` (the rates' noise, `analysis.signals.rate_noise`), read over
        windows ``tempo`` / `SLOW_TEMPO` times as long; otherwise this rule."""
        if tempo <= SLOW_TEMPO:
            return self
        return replace(self, speed_m_s=max(self.speed_m_s * SLOW_TEMPO / tempo,
                                           2.0 * noise_m_s),
                       window_scale=self.window_scale * tempo / SLOW_TEMPO)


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


def find_pauses(sig: TugSignals, rule: PauseRule | None = None) -> BoolArray:
    """Frames of the recording that belong to a pause; shape (N,).

    Parameters
    ----------
    sig : TugSignals
    rule : PauseRule, optional
    """
    rule = rule or PauseRule()
    upright = sig.height_rel > upright_threshold(sig.height_rel)
    speed, turning = _rates(sig, rule.window_scale)
    still = upright & (speed < rule.speed_m_s) & (turning < rule.rotation_deg_s)
    for (_, end), (nxt, _) in pairwise(runs(still)):
        if not upright[end:nxt].all():
            continue
        gap_s = (nxt - end) / sig.fps
        if gap_s <= rule.max_break_s or (gap_s <= rule.max_sway_s
                                         and _sways(sig, end - 1, nxt, rule)):
            still[end:nxt] = True
    out = np.zeros(len(sig), dtype=bool)
    for a, b in runs(still):
        if (b - a) / sig.fps >= rule.min_s:
            out[a:b] = True
    return out


def _rates(sig: TugSignals, scale: float) -> tuple[npt.NDArray[np.float64],
                                                  npt.NDArray[np.float64]]:
    """The pelvis speed (over the floor and up or down, m/s) and how fast the body turns
    (deg/s) per frame, over the signals' windows (`analysis.features`) times ``scale``."""
    if scale <= 1.0:
        return np.hypot(sig.speed, sig.rate(sig.height_m)), sig.rotation_rate_deg_s
    window = sig.rate_window_s * scale
    floor = np.linalg.norm(derivative(sig.pelvis_xy, sig.fps, VELOCITY_WINDOW_S * scale),
                           axis=1)
    return (np.hypot(floor, derivative(sig.height_m, sig.fps, window)),
            np.abs(derivative(sig.rotation_deg, sig.fps, window)))


def _sways(sig: TugSignals, last: int, nxt: int, rule: PauseRule) -> bool:
    """Whether the pelvis stays within ``rule.sway_m`` of where it was at frame ``last``
    and the body within ``rule.sway_deg`` of the way it faced then, up to frame ``nxt``."""
    span = slice(last, nxt + 1)
    moved = np.linalg.norm(sig.pelvis_xy[span] - sig.pelvis_xy[last], axis=1)
    turned = np.abs(sig.rotation_deg[span] - sig.rotation_deg[last])
    return bool(moved.max() < rule.sway_m and turned.max() < rule.sway_deg)
