"""Spatio-temporal gait parameters of the TUG walks, from the feet (pure numpy).

Input: heel and toe (foot index) trajectories in a levelled floor frame (x, y horizontal,
z up), the frame rate and the walk intervals. Definitions (``docs/gait.md``):

1. **Stance and swing.** A foot is in stance while the horizontal speed of its centre
   (mean of heel and toe; Savitzky-Golay derivative over `SMOOTH_S`) is below
   `STANCE_SPEED_FRACTION` of the walk's fast foot speed (95th percentile of both feet);
   runs shorter than `MIN_PHASE_S` are absorbed; a walk whose feet never pass
   `MIN_SWING_SPEED` took no step.
2. **Events** (the foot-velocity method, O'Connor et al. 2007, refined to the frame): a
   *heel strike* is the first frame the heel is at rest again (where its backward-difference
   speed reaches its minimum after the swing), a *toe-off* the last frame the toe is at rest
   (where its forward-difference speed starts to rise). Stance runs from a heel strike to
   the next toe-off of the same foot, swing from that toe-off to the next heel strike.
3. **Direction of progression** ``u``: the direction of the walk's strides (heel
   displacements between consecutive heel strikes of the same foot, summed over both feet);
   ``n`` is horizontal, perpendicular to it.
4. A **step** runs from a heel strike of one foot to the next heel strike, of the other
   foot. Its *length* is the heel-to-heel distance along ``u`` at the second heel strike,
   its *width* the same distance along ``n``; step time is the time between the two.
   A **stride** runs between consecutive heel strikes of the same foot; its length is the
   horizontal heel displacement.
5. **Cadence** = 60 / mean step time (steps/min); **gait speed** = sum of step lengths /
   sum of step times; **double support** = the mean share of a stride during which both
   feet are in stance (initial plus terminal double support, % of the gait cycle).
6. **Gaps.** Where the feet were not tracked (frames filled across a gap), no event is
   placed, and no step or stride that spans such a frame is counted; a heel strike of
   both feet in the same frame is no step.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from analysis.signals import derivative
from iaso.skeleton import Landmark

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

#: A foot is in stance below this fraction of the walk's fast foot speed.
STANCE_SPEED_FRACTION = 0.25
#: Stance or swing runs shorter than this are noise, absorbed by their neighbours.
MIN_PHASE_S = 0.15
#: A walk whose feet are never faster than this (m/s, 95th percentile) took no step.
MIN_SWING_SPEED = 0.3
#: Window of the smoothed foot speed that decides stance and swing.
SMOOTH_S = 0.2
#: How far (s) an event may move from the coarse stance/swing transition when refined.
REFINE_S = 0.12
SIDES = ("left", "right")
HEELS = (Landmark.LEFT_HEEL, Landmark.RIGHT_HEEL)
TOES = (Landmark.LEFT_FOOT_INDEX, Landmark.RIGHT_FOOT_INDEX)


@dataclass(frozen=True)
class FootEvents:
    """Heel strikes and toe-offs of one foot (frame indices, ascending)."""

    heel_strikes: IntArray
    toe_offs: IntArray


def _horizontal_speed(p: FloatArray, fps: float, kind: str) -> FloatArray:
    """Horizontal speed (m/s) of a trajectory (N, 3): central, forward or backward
    differences (NaN where undefined)."""
    xy = p[:, :2]
    out = np.full(len(p), np.nan)
    if len(p) < 2:
        return out
    step = np.linalg.norm(np.diff(xy, axis=0), axis=1) * fps
    if kind == "forward":
        out[:-1] = step
    elif kind == "backward":
        out[1:] = step
    else:
        out[1:-1] = np.linalg.norm(xy[2:] - xy[:-2], axis=1) * fps / 2
        out[0], out[-1] = step[0], step[-1]
    return out


def _coarse_speed(p: FloatArray, fps: float) -> FloatArray:
    """Horizontal speed (m/s) of a trajectory (N, 3), smoothed over `SMOOTH_S` (a
    Savitzky-Golay derivative) so that jitter does not split a stance."""
    return np.linalg.norm(derivative(p[:, :2], fps, SMOOTH_S), axis=1)


def _runs(mask: npt.NDArray[np.bool_]) -> list[tuple[int, int, bool]]:
    """Runs (start, end exclusive, value) of a boolean array."""
    if not mask.size:
        return []
    edges = np.flatnonzero(np.diff(mask.astype(np.int8))) + 1
    starts = np.r_[0, edges]
    ends = np.r_[edges, mask.size]
    return [(int(a), int(b), bool(mask[a])) for a, b in zip(starts, ends, strict=True)]


def stance_mask(speed: FloatArray, threshold: float, fps: float) -> npt.NDArray[np.bool_]:
    """Stance (True) where ``speed`` (N,) is below ``threshold``, runs shorter than
    `MIN_PHASE_S` (inside the array) flipped to their neighbours' value."""
    mask = np.nan_to_num(speed, nan=np.inf) < threshold
    shortest = max(1, round(MIN_PHASE_S * fps))
    changed = True
    while changed:
        changed = False
        runs = _runs(mask)
        for i, (a, b, _value) in enumerate(runs):
            if 0 < i < len(runs) - 1 and b - a < shortest:
                mask[a:b] = not mask[a]
                changed = True
                break
    return mask


def foot_events(heel: FloatArray, toe: FloatArray, fps: float, lo: int, hi: int,
                threshold: float) -> FootEvents:
    """Heel strikes and toe-offs of one foot inside frames ``[lo, hi)``.

    heel, toe : ndarray of shape (N, 3), floor frame, metres.
    threshold : stance speed (m/s) of the foot centre.
    """
    centre = _coarse_speed((heel + toe) / 2, fps)
    back = _horizontal_speed(heel, fps, "backward")
    fwd = _horizontal_speed(toe, fps, "forward")
    mask = stance_mask(centre[lo:hi], threshold, fps)
    reach = max(1, round(REFINE_S * fps))
    strikes, offs = [], []
    for a, _b, stance in _runs(mask)[1:]:
        c = lo + a
        i = c
        if stance:  # swing -> stance: walk to the heel's speed minimum; it came to rest
            while i + 1 < min(hi, c + reach) and back[i + 1] < back[i]:
                i += 1
            strikes.append(i - 1)
        else:  # stance -> swing: walk back to the toe's speed minimum; it moves after it
            while i - 1 > max(lo, c - reach) and fwd[i - 1] < fwd[i]:
                i -= 1
            offs.append(i + 1)
    return FootEvents(np.array(strikes, dtype=np.int64), np.array(offs, dtype=np.int64))


def _seen_throughout(unseen: IntArray, a: npt.ArrayLike, b: npt.ArrayLike) -> npt.NDArray:
    """Whether frames ``a`` to ``b`` (inclusive; ints or arrays) were all tracked, from the
    running count of untracked frames ``unseen`` (N + 1,): ``r_[0, cumsum(~seen)]``."""
    return unseen[np.asarray(b) + 1] == unseen[np.asarray(a)]


def _tracked(ev: FootEvents, unseen: IntArray) -> FootEvents:
    """The events of ``ev`` in tracked frames (``unseen`` as for `_seen_throughout`)."""
    def keep(f: IntArray) -> IntArray:
        return f[_seen_throughout(unseen, f, f)]
    return FootEvents(keep(ev.heel_strikes), keep(ev.toe_offs))


def _mean(values: Sequence[float], digits: int) -> float | None:
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    return round(float(v.mean()), digits) if v.size else None


def _progression(heel: FloatArray, events: list[FootEvents]) -> FloatArray | None:
    """Unit horizontal direction (2,) of progression: the sum of the strides (heel
    displacement between consecutive heel strikes of one foot, parallel to the walk whatever
    the step width); None without a stride."""
    total = np.zeros(2)
    for s, ev in enumerate(events):
        hs = ev.heel_strikes
        if len(hs) > 1:
            total += heel[hs[-1], s, :2] - heel[hs[0], s, :2]
    norm = float(np.linalg.norm(total))
    return total / norm if norm > 0 else None


def _side_figures(ev: FootEvents, heel: FloatArray, fps: float, unseen: IntArray
                  ) -> dict[str, object]:
    """Stride, stance and swing figures of one foot; heel (N, 3); ``unseen`` the running
    count of untracked frames (N + 1,; see `_seen_throughout`), strides across them left
    out."""
    hs, to = ev.heel_strikes, ev.toe_offs
    stance, swing, stride_t, stride_m, share = [], [], [], [], []
    for a, b in itertools.pairwise(hs):
        if not _seen_throughout(unseen, a, b):
            continue
        offs = to[(to > a) & (to < b)]
        stride_t.append((b - a) / fps)
        stride_m.append(float(np.linalg.norm(heel[b, :2] - heel[a, :2])))
        if len(offs) == 1:  # else an event was missed: no stance/swing split
            stance.append((offs[0] - a) / fps)
            swing.append((b - offs[0]) / fps)
            share.append(100 * (offs[0] - a) / (b - a))
    return {
        "heel_strikes": len(hs), "stride_length_m": _mean(stride_m, 3),
        "stride_time_s": _mean(stride_t, 3), "stance_s": _mean(stance, 3),
        "swing_s": _mean(swing, 3), "stance_percent": _mean(share, 1),
        "heel_strike_frames": [int(f) for f in hs], "toe_off_frames": [int(f) for f in to],
    }


def _double_support(events: list[FootEvents], lo: int, hi: int, unseen: IntArray
                    ) -> float | None:
    """Mean percent of a stride (heel strike to heel strike of one foot, both feet's
    strides) during which both feet are in stance (from a heel strike to the next
    toe-off); strides where a foot's state is not known throughout, or across untracked
    frames (``unseen``: their running count, (N + 1,)), are left out."""
    state = np.full((2, hi - lo), -1, dtype=np.int8)  # -1 unknown, 1 stance, 0 swing
    for s, ev in enumerate(events):
        marks = sorted([(int(f), 1) for f in ev.heel_strikes] +
                       [(int(f), 0) for f in ev.toe_offs])
        for (f, kind), (g, _) in itertools.pairwise(marks):
            state[s, f - lo:g - lo] = kind
    both = (state == 1).all(axis=0)
    shares = [100 * float(both[a - lo:b - lo].mean())
              for ev in events for a, b in itertools.pairwise(ev.heel_strikes)
              if (state[:, a - lo:b - lo] >= 0).all() and _seen_throughout(unseen, a, b)]
    return _mean(shares, 1)


def walk_gait(heel: FloatArray, toe: FloatArray, fps: float, lo: int,
              hi: int, seen: npt.NDArray[np.bool_] | None = None) -> dict[str, object]:
    """The gait parameters of one walk (frames ``[lo, hi)``), as in the module docstring.

    Parameters
    ----------
    heel, toe : ndarray of shape (N, 2, 3)
        Left and right heel and toe, floor frame (x, y horizontal, z up), metres.
    fps : float
    lo, hi : int
        The walk's frames.
    seen : ndarray of shape (N,), bool, optional
        Frames in which the feet were tracked (default all); see the module's point 6.

    Returns
    -------
    dict
        ``steps``, ``cadence_steps_per_min``, ``gait_speed_m_s``, ``step_width_m``,
        ``double_support_percent`` and per side (``left``, ``right``): ``step_length_m``
        (steps ending with that foot), ``heel_strikes``, ``stride_length_m``,
        ``stride_time_s``, ``stance_s``, ``swing_s``, ``stance_percent`` and the event
        frames. None where a figure cannot be measured (too few events).
    """
    centre = (heel + toe) / 2
    speeds = np.stack([_coarse_speed(centre[:, s], fps)[lo:hi] for s in range(2)])
    fast = np.nanpercentile(speeds, 95) if np.isfinite(speeds).any() else np.nan
    if not fast > MIN_SWING_SPEED:
        return {"steps": 0}
    seen = np.ones(len(heel), dtype=bool) if seen is None else np.asarray(seen, dtype=bool)
    unseen = np.r_[0, np.cumsum(~seen)]  # see _seen_throughout
    events = [_tracked(foot_events(heel[:, s], toe[:, s], fps, lo, hi,
                                   STANCE_SPEED_FRACTION * fast), unseen)
              for s in range(2)]
    strikes = sorted((int(f), s) for s, ev in enumerate(events) for f in ev.heel_strikes)
    u = _progression(heel, events)
    lengths: list[list[float]] = [[], []]
    widths, times = [], []
    for (f0, s0), (f1, s1) in itertools.pairwise(strikes):
        if s0 == s1 or u is None or f1 == f0 or not _seen_throughout(unseen, f0, f1):
            continue  # a missed heel strike in between, both feet at once or a gap: no step
        d = heel[f1, s1, :2] - heel[f1, s0, :2]
        if not np.isfinite(d).all():
            continue
        lengths[s1].append(float(d @ u))
        widths.append(abs(float(d @ np.array([-u[1], u[0]]))))
        times.append((f1 - f0) / fps)
    out: dict[str, object] = {
        "steps": len(strikes),
        "cadence_steps_per_min": round(60.0 / float(np.mean(times)), 1) if times else None,
        "gait_speed_m_s": (round(sum(lengths[0] + lengths[1]) / sum(times), 3)
                           if times else None),
        "step_width_m": _mean(widths, 3),
        "double_support_percent": _double_support(events, lo, hi, unseen),
    }
    for s, side in enumerate(SIDES):
        out[side] = {"step_length_m": _mean(lengths[s], 3),
                     **_side_figures(events[s], heel[:, s], fps, unseen)}
    return out


#: Ranges of human gait, walking or shuffling (per walk: cadence, step length and width,
#: double support, stance share): a figure outside them says the sensor lost the feet, not
#: how the person walks.
PLAUSIBLE = {"cadence_steps_per_min": (30.0, 200.0), "step_length_m": (0.05, 1.2),
             "step_width_m": (0.0, 0.6), "double_support_percent": (0.0, 70.0),
             "stance_percent": (45.0, 90.0)}


def implausible(walk: dict[str, object]) -> list[str]:
    """The figures of a `walk_gait` result outside `PLAUSIBLE`, each as ``name value``
    (per side as ``side.name value``)."""
    out = []
    for key, (lo, hi) in PLAUSIBLE.items():
        for where, figures in (("", walk), *((f"{s}.", walk.get(s)) for s in SIDES)):
            v = figures.get(key) if isinstance(figures, dict) else None
            if isinstance(v, (int, float)) and not lo <= v <= hi:
                out.append(f"{where}{key} {v:g}")
    return out


def feet(points: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Heels and toes (N, 2, 3) of landmarks (N, 33, 3), left then right: the heel, or the
    ankle where the heel is missing (a Kinect skeleton has no heel), and the foot index."""
    p = np.asarray(points, dtype=float)
    heel = p[:, list(HEELS)]
    ankle = p[:, [Landmark.LEFT_ANKLE, Landmark.RIGHT_ANKLE]]
    heel = np.where(np.isfinite(heel).all(axis=-1, keepdims=True), heel, ankle)
    return heel, p[:, list(TOES)]


def gait_parameters(heel: FloatArray, toe: FloatArray, fps: float,
                    walks: dict[str, tuple[int, int]],
                    seen: npt.NDArray[np.bool_] | None = None
                    ) -> dict[str, dict[str, object]]:
    """`walk_gait` of each named walk interval (e.g. ``{"walk_out": (lo, hi)}``), with the
    figures outside the range of human gait listed under ``implausible``; ``seen`` (N,)
    the frames in which the feet were tracked (default all)."""
    heel, toe = np.asarray(heel, dtype=float), np.asarray(toe, dtype=float)
    if heel.shape != toe.shape or heel.ndim != 3 or heel.shape[1:] != (2, 3):
        raise ValueError(f"heel and toe must have shape (N, 2, 3), got {heel.shape} and "
                         f"{toe.shape}")
    out = {}
    for name, (lo, hi) in walks.items():
        walk = walk_gait(heel, toe, fps, lo, hi, seen)
        walk["implausible"] = implausible(walk)
        out[name] = walk
    return out
