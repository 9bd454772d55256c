"""Clinical TUG metrics of a segmented trial (pure numpy/scipy).

Steps are the alternating extremes of the ankle separation along the walking direction
(each foot passing in front of the other once per step). The turn angle is the body
heading (normal of the hip and shoulder lines) when the skeleton is tracked front and
back; a sensor that only tracks people facing it (a Kinect mirrors a person walking away)
fails that check, and the heading of the pelvis path is used instead.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.signal import find_peaks

from analysis.features import TugSignals
from analysis.gait import feet, gait_parameters
from analysis.segmentation import Trial
from analysis.signals import derivative, smooth, walking_pace

FloatArray = npt.NDArray[np.float64]

#: Minimum prominence (m) of an ankle-separation extreme to count as a step.
STEP_PROMINENCE_M = 0.08
#: Minimum time between two steps.
MIN_STEP_INTERVAL_S = 0.25
#: Pelvis speed above which the direction of travel is meaningful.
MOVING_SPEED = 0.25
#: For a slower walker, the share of their own walking speed above which they travel, and
#: the least such speed (m/s; 1 cm of landmark noise wandering over 0.3 s reads 0.03 m/s).
TRAVEL_SHARE, MIN_TRAVEL_SPEED = 0.3, 0.08
#: A turn of the walking direction larger than this is a pelvis path that loops where the
#: sensor lost the turning body, not the body turning (a TUG turns about 180 deg).
MAX_PATH_TURN_DEG = 360.0
#: A slow walker's direction of travel is the path's over this distance either way, metres.
HEADING_ARC_M = 0.05


def step_frames(sig: TugSignals, lo: int = 0, hi: int | None = None) -> npt.NDArray[np.int64]:
    """Frames of steps (extremes of the ankle separation) in ``[lo, hi)``.

    The separation is ``(left ankle - right ankle)`` projected on the direction of travel
    (the smoothed pelvis velocity; the walking axis where the pelvis is still), so that the
    hip width does not leak into it while the person turns. A step ends when the swinging
    foot is farthest in front.
    """
    sep = smooth(ankle_separation(sig), sig.fps, 0.15)
    sep = np.nan_to_num(sep)
    dist = max(1, round(MIN_STEP_INTERVAL_S * sig.fps))
    peaks = np.concatenate([find_peaks(sep, prominence=STEP_PROMINENCE_M, distance=dist)[0],
                            find_peaks(-sep, prominence=STEP_PROMINENCE_M, distance=dist)[0]])
    hi = len(sep) if hi is None else hi
    return np.sort(peaks[(peaks >= lo) & (peaks < hi)])


def ankle_separation(sig: TugSignals) -> FloatArray:
    """Left minus right ankle along the direction the body faces (the body heading when
    it is tracked front and back, else the smoothed direction of travel), metres; (N,)."""
    if body_faces_travel(sig):
        ang = np.radians(sig.body_heading_deg)
        direction = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    else:
        vel = smooth(sig.velocity_xy, sig.fps, 0.5)
        speed = np.linalg.norm(vel, axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            direction = np.where((speed > MOVING_SPEED)[:, None], vel / speed[:, None],
                                 sig.axis_xy[None, :])
    return np.sum((sig.feet_xy[:, 0] - sig.feet_xy[:, 1]) * direction, axis=1)


def body_faces_travel(sig: TugSignals, mask: npt.NDArray[np.bool_] | None = None) -> bool:
    """True when, walking both ways along the walkway, the body faces its direction of
    travel (front and back of the person tracked): then the body heading measures turns.
    ``mask`` (N,) restricts the frames considered."""
    ang = np.radians(sig.body_heading_deg)
    facing = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    fast = sig.speed > MOVING_SPEED if mask is None else mask & (sig.speed > MOVING_SPEED)
    v_axis = sig.forward_velocity
    ok = []
    for sel in (fast & (v_axis > 0), fast & (v_axis < 0)):
        if sel.sum() < 5:
            return False
        vdir = sig.velocity_xy[sel] / sig.speed[sel, None]
        ok.append(float(np.mean(np.sum(vdir * facing[sel], axis=1) > 0.5)) > 0.7)
    return all(ok)


def path_heading_deg(sig: TugSignals) -> FloatArray:
    """Unwrapped direction of travel (degrees) per frame: of the smoothed pelvis velocity,
    interpolated where the pelvis is slower than `MOVING_SPEED`; for a slow walker (whose
    `travel_speed` is under it: the pelvis is under 0.25 m/s through most of the turn, and
    the interpolation jumped across it), of the pelvis path from `HEADING_ARC_M` behind to
    as far ahead along the distance walked, which follows the path however slowly it is
    walked and holds where the person stands."""
    limit = travel_speed(sig)
    if limit < MOVING_SPEED:
        return _heading_along_path(sig, limit)
    moving = sig.speed > MOVING_SPEED
    t = np.arange(len(sig))
    if moving.sum() < 2:
        return np.zeros(len(sig))
    vel = smooth(sig.velocity_xy, sig.fps, 0.5)
    ang = np.unwrap(np.arctan2(vel[moving, 1], vel[moving, 0]))
    return np.degrees(np.interp(t, t[moving], ang))


def _heading_along_path(sig: TugSignals, limit: float) -> FloatArray:
    """Unwrapped direction (degrees) of the pelvis path over `HEADING_ARC_M` of distance
    walked either way of each frame, counting the distance where the pelvis is faster than
    ``limit`` (m/s); (N,)."""
    xy = sig.pelvis_xy
    step = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    moving = (sig.speed[1:] > limit) & np.isfinite(step)
    walked = np.concatenate([[0.0], np.cumsum(np.where(moving, step, 0.0))])
    if walked[-1] < 2 * HEADING_ARC_M:
        return np.zeros(len(sig))
    keep = np.concatenate([[True], np.diff(walked) > 0])
    at = walked[keep]

    def position(s: FloatArray) -> FloatArray:
        s = np.clip(s, at[0], at[-1])
        return np.stack([np.interp(s, at, xy[keep, i]) for i in range(2)], axis=1)

    d = position(walked + HEADING_ARC_M) - position(walked - HEADING_ARC_M)
    return np.degrees(np.unwrap(np.arctan2(d[:, 1], d[:, 0])))


def travel_speed(sig: TugSignals) -> float:
    """Pelvis speed above which the person travels, m/s: `MOVING_SPEED`, or for a slow
    walker `TRAVEL_SHARE` of their own walking speed (the 90th percentile of the pelvis
    speed), at least `MIN_TRAVEL_SPEED`."""
    pace = walking_pace(sig.speed)
    if np.isnan(pace):
        return MOVING_SPEED
    return float(np.clip(TRAVEL_SHARE * pace, MIN_TRAVEL_SPEED, MOVING_SPEED))


def turn_angle_deg(sig: TugSignals, trial: Trial) -> tuple[FloatArray, str]:
    """Turn angle signal (N,) in degrees, 0 at the start of the trial's turn (positive
    = counter-clockwise seen from above = to the left), and its source."""
    in_trial = np.zeros(len(sig), dtype=bool)
    in_trial[trial.first_frame:trial.end_frame] = True
    if body_faces_travel(sig, in_trial):
        ang, source = sig.body_heading_deg, "body heading"
    else:
        ang, source = path_heading_deg(sig), "walking direction"
    start = trial.boundaries.get("turn_start")
    return ang - ang[start if start is not None else 0], source


def _phase_mask(trial: Trial, name: str, n: int) -> npt.NDArray[np.bool_]:
    m = np.zeros(n, dtype=bool)
    for p, a, b in trial.phases:
        if p == name:
            m[a:b] = True
    return m


@dataclass
class TrialMetrics:
    """Metrics of one trial; None where the phase it needs was not found."""

    total_time_s: float | None
    total_time_at_least: bool
    phase_durations_s: dict[str, float]
    steps: dict[str, int]
    cadence_steps_per_min: float | None
    gait_speed_m_s: dict[str, float]  # median speed along the walkway in each walk
    turn_duration_s: float | None
    turn_angle_deg: float | None
    turn_side: str | None
    turn_peak_velocity_deg_s: float | None
    turn_angle_source: str | None
    trunk_flexion_peak_deg: dict[str, float]
    walk_distance_m: float | None
    posture: dict[str, dict[str, float]] | None
    gait: dict[str, dict[str, object]]  # per walk, `analysis.gait.walk_gait`

    def to_dict(self) -> dict[str, object]:
        return dict(self.__dict__)


def trial_metrics(sig: TugSignals, trial: Trial,
                  posture: list[str] | None = None) -> TrialMetrics:
    """All metrics of one trial.

    Parameters
    ----------
    sig : TugSignals
    trial : Trial
    posture : list of str of length N, optional
        Per-frame posture labels from the posture classifier (``posture`` column).
    """
    n, fps = len(sig), sig.fps
    durations: dict[str, float] = {}
    for name, a, b in trial.phases:
        durations[name] = round(durations.get(name, 0.0) + (b - a) / fps, 3)
    bounds = trial.boundaries
    total = None
    if trial.has_total:
        total = round((bounds["seated"] - bounds["start"]) / fps, 3)
    at_least = total is not None and trial.total_is_lower_bound
    steps, speeds, walk_frames = {}, {}, 0
    for name in ("walk_out", "walk_back"):
        mask = _phase_mask(trial, name, n)
        if not mask.any():
            continue
        idx = np.flatnonzero(mask)
        steps[name] = int(np.isin(step_frames(sig), idx).sum())
        walk_frames += len(idx)
        # median speed: robust to a boundary that cuts into the slower turn next to it
        speeds[name] = round(float(np.median(np.abs(sig.forward_velocity[idx]))), 3)
    cadence = (round(60.0 * sum(steps.values()) / (walk_frames / fps), 1)
               if walk_frames else None)
    turn = _turn_metrics(sig, trial)
    flex = {}
    for name in ("sit_to_stand", "turn_to_sit"):
        mask = _phase_mask(trial, name, n)
        if mask.any():
            flex[name] = round(float(np.nanmax(sig.trunk_deg[mask])), 1)
    walk = None
    if trial.bout.turn >= 0:
        walk = round(float(sig.path_m[trial.bout.turn] - trial.bout.chair_m), 3)
    return TrialMetrics(
        total_time_s=total, total_time_at_least=at_least, phase_durations_s=durations, steps=steps,
        cadence_steps_per_min=cadence, gait_speed_m_s=speeds, **turn,
        trunk_flexion_peak_deg=flex, walk_distance_m=walk,
        posture=_posture_summary(trial, posture) if posture is not None else None,
        gait=_gait(sig, trial),
    )


def _gait(sig: TugSignals, trial: Trial) -> dict[str, dict[str, object]]:
    """Gait parameters (`analysis.gait`) of each walk phase of the trial."""
    walks = {}
    for name in ("walk_out", "walk_back"):
        idx = np.flatnonzero(_phase_mask(trial, name, len(sig)))
        if idx.size:
            walks[name] = (int(idx[0]), int(idx[-1]) + 1)
    return gait_parameters(*feet(sig.floor_points_m), sig.fps, walks, sig.feet_seen)


def _turn_metrics(sig: TugSignals, trial: Trial) -> dict[str, object]:
    mask = _phase_mask(trial, "turn", len(sig))
    keys = ("turn_duration_s", "turn_angle_deg", "turn_side", "turn_peak_velocity_deg_s",
            "turn_angle_source")
    if not mask.any():
        return dict.fromkeys(keys)
    ang, source = turn_angle_deg(sig, trial)
    idx = np.flatnonzero(mask)
    total = float(ang[idx[-1]] - ang[idx[0]])
    # a pelvis path that loops where the sensor loses the turning body (the Kinect trials
    # three times as slow: up to 585 deg): no angle, and no side, can be read
    looped = source == "walking direction" and abs(total) > MAX_PATH_TURN_DEG
    # the walking direction's rate near the turn point is the pelvis's path bending, not
    # the body turning (170-840 deg/s on the Kinect dev trials): no peak velocity from it
    peak = None
    if source == "body heading":
        peak = round(float(np.max(np.abs(derivative(ang, sig.fps, 0.3)[idx]))), 1)
    angle, side = (None, None) if looped else (round(abs(total), 1),
                                                "left" if total > 0 else "right")
    return dict(zip(keys, (round(len(idx) / sig.fps, 3), angle, side, peak, source),
                    strict=True))


def _posture_summary(trial: Trial, posture: list[str]) -> dict[str, dict[str, float]]:
    """Per phase, the fraction of frames with each posture label."""
    out: dict[str, Counter[str]] = {}
    for name, a, b in trial.phases:
        out.setdefault(name, Counter()).update(p for p in posture[a:b] if p)
    return {name: {k: round(v / sum(c.values()), 3) for k, v in c.most_common()}
            for name, c in out.items() if c}
