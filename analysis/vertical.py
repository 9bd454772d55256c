"""The vertical and the floor of a TUG recording, found from the recording itself.

A given up axis (``--up``, a calibrated session's ``up_axis``) is only a hint: a Kinect or a
robot's camera looks down at the walkway a few degrees, a tripod stands crooked, a phone
is held tilted. The vertical is measured from the body instead, in two steps:

1. **Body axis.** While the person stands or walks, the line from the ankles to the
   shoulders is close to vertical: its mean direction over the frames in which the body is
   extended (ankle-to-shoulder distance within 10 % of its longest) gives the vertical to a
   few degrees, with no hint at all. A forward trunk lean biases it along the walking
   direction only; sideways, it is the best cue a landmark skeleton has (the feet of one
   walk lie too close to a line for the floor plane to fix the sideways tilt; measured on
   the 35 dev trials, the floor plane of the still feet strayed up to 16 degrees).
2. **Level walk.** Walking on a flat floor keeps the pelvis at one height: the tilt along
   the walking direction is set so that the pelvis height does not change with the
   position along the walkway (a straight-line fit over the upright frames with the
   pelvis moving; needs at least 1 m of walking). Moving is faster than 0.3 m/s; a patient
   who never walks 1 m that fast (a 40 s TUG walks at about 0.25 m/s) is moving faster
   than `WALKING_SHARE` of their own walking speed (`walking_frames`).

Both steps are geometry of the recording only, so a sensor tilted by any angle gives the
same vertical in the body's terms; `body_frame` then gives the recording's own axes (the
vertical and the walking direction), in which the analysis works, so that nothing after
depends on how the sensor was held. The result is compared with the hint: more than
`HINT_WARNING_DEG` apart is reported. The floor is the median height of the lowest foot
landmark while a foot is still; too little of that (`MIN_CONTACT_S`) is reported too.
Pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from analysis.errors import LandmarkError
from analysis.signals import (
    ANKLES,
    FEET,
    HIPS,
    SHOULDERS,
    derivative,
    frame_from_up,
    midpoint,
    walking_pace,
)

FloatArray = npt.NDArray[np.float64]

#: Disagreement between the estimated vertical and the hint that is reported.
HINT_WARNING_DEG = 20.0
#: Frames whose ankle-to-shoulder distance is within this fraction of the longest count as
#: the body extended (standing or walking).
EXTENDED_FRACTION = 0.9
#: Body-axis directions further than this from their mean are left out of it.
AXIS_OUTLIER_DEG = 20.0
#: Walking needed for the level-walk step, metres along the walkway.
MIN_WALK_M = 1.0
#: Pelvis speed above which a frame counts as walking, m/s.
WALKING_SPEED_M_S = 0.3
#: For a slower walker: the share of their own walking speed (the 90th percentile of the
#: extended frames' pelvis speed) above which a frame counts as walking, and the least speed.
WALKING_SHARE, MIN_WALKING_SPEED_M_S = 0.3, 0.1
#: A foot landmark slower than this is still (standing on the floor), m/s.
STILL_FOOT_M_S = 0.15
#: Least time with a still foot for the floor to be trusted, seconds.
MIN_CONTACT_S = 1.0


@dataclass(frozen=True)
class Vertical:
    """The vertical of a recording.

    Attributes
    ----------
    up : ndarray of shape (3,), unit vector in the input coordinates.
    method : how it was found (``"body axis + level walk"``, ``"body axis"``, ``"hint"``).
    hint : ndarray of shape (3,) or None, the given up axis.
    angle_to_hint_deg : angle between ``up`` and ``hint`` (None without a hint).
    body_axis_deg : angle between ``up`` and the body axis alone.
    floor_contact_s : time with a still foot on the floor.
    warnings : what a user should know (hint far off, no floor contact).
    """

    up: FloatArray
    method: str
    hint: FloatArray | None = None
    angle_to_hint_deg: float | None = None
    body_axis_deg: float = 0.0
    floor_contact_s: float = 0.0
    warnings: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, object]:
        return {"up": [round(float(v), 4) for v in self.up], "method": self.method,
                "hint": None if self.hint is None else [float(v) for v in self.hint],
                "angle_to_hint_deg": None if self.angle_to_hint_deg is None
                else round(self.angle_to_hint_deg, 2),
                "body_axis_deg": round(self.body_axis_deg, 2),
                "floor_contact_s": round(self.floor_contact_s, 2), "warnings": self.warnings}


def angle_deg(a: FloatArray, b: FloatArray) -> float:
    """Angle between two vectors (3,), degrees."""
    c = float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)))
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def _unit(v: FloatArray) -> FloatArray:
    with np.errstate(invalid="ignore", divide="ignore"):
        return v / np.linalg.norm(v, axis=-1, keepdims=True)


def body_axis(points: FloatArray) -> tuple[FloatArray, npt.NDArray[np.bool_]]:
    """Mean ankle-to-shoulder direction over the frames with the body extended, outliers
    (further than `AXIS_OUTLIER_DEG` from a first mean) left out; (unit vector (3,), the
    extended frames (N,)). ``points`` (N, 33, 3), gaps filled."""
    axis = midpoint(points, SHOULDERS) - midpoint(points, ANKLES)
    length = np.linalg.norm(axis, axis=1)
    ok = np.isfinite(length)
    if ok.sum() == 0:
        raise LandmarkError("no frame with both shoulders and ankles: no body axis")
    extended = ok & (length >= EXTENDED_FRACTION * np.nanpercentile(length[ok], 95))
    d = _unit(axis[extended])
    mean = _unit(d.mean(axis=0))
    keep = d @ mean > np.cos(np.radians(AXIS_OUTLIER_DEG))
    if keep.sum() >= 3:
        mean = _unit(d[keep].mean(axis=0))
    return mean, extended


def level_walk(pelvis: FloatArray, up: FloatArray, fps: float,
               moving: npt.NDArray[np.bool_]) -> FloatArray | None:
    """``up`` (3,) tilted along the walking direction so that the pelvis path of the
    ``moving`` frames (N,) is level; None when they cover less than `MIN_WALK_M`."""
    frame = frame_from_up(up)
    p = pelvis[moving & np.isfinite(pelvis).all(axis=1)]
    if len(p) < fps:
        return None
    hz = frame.horizontal(p)
    centred = hz - hz.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    s = centred @ vt[0]
    if np.ptp(s) < MIN_WALK_M:
        return None
    slope = float(np.polyfit(s, frame.height(p), 1)[0])
    d3 = vt[0][0] * frame.h1 + vt[0][1] * frame.h2
    return _unit(up - slope * d3)


def floor_contact_s(points: FloatArray, up: FloatArray, fps: float) -> float:
    """Time in which the lowest foot landmark is still and at floor level (within 5 cm of
    the median of such frames), seconds."""
    feet = points[:, list((*ANKLES, *FEET))]
    h = feet @ up
    speed = np.linalg.norm(derivative(np.nan_to_num(feet), fps), axis=-1)
    h = np.where(np.isfinite(h) & (speed < STILL_FOOT_M_S), h, np.inf)
    low = h.min(axis=1)
    low = low[np.isfinite(low)]
    if not len(low):
        return 0.0
    return float((np.abs(low - np.median(low)) < 0.05).sum() / fps)


def body_frame(points: FloatArray, up: FloatArray) -> FloatArray:
    """The rotation (3, 3) whose rows are the recording's own axes: x the main horizontal
    direction of the pelvis path (pointing away from where it starts), y = z x x, z ``up``.
    ``points @ R.T`` are the same, whatever the sensor's orientation."""
    up = _unit(np.asarray(up, dtype=float))
    frame = frame_from_up(up)
    pelvis = midpoint(points, HIPS)
    ok = np.isfinite(pelvis).all(axis=1)
    hz = frame.horizontal(pelvis[ok])
    if len(hz) < 2:
        x = frame.h1
    else:
        centred = hz - hz.mean(axis=0)
        d = np.linalg.svd(centred, full_matrices=False)[2][0]
        start = centred[: max(1, len(centred) // 10)].mean(axis=0)
        if start @ d > 0:
            d = -d
        x = d[0] * frame.h1 + d[1] * frame.h2
    return np.stack([x, np.cross(up, x), up])


def walking_frames(pelvis: FloatArray, up: FloatArray, fps: float,
                   extended: npt.NDArray[np.bool_], speed: FloatArray) -> npt.NDArray[np.bool_]:
    """The ``extended`` frames (N,) with the pelvis walking: faster than
    `WALKING_SPEED_M_S`, or, when those cover less than `MIN_WALK_M` (a slow patient),
    faster than `WALKING_SHARE` of the person's own walking speed, at least
    `MIN_WALKING_SPEED_M_S`. (The slower frames of a normal walker are its first and last
    steps, with the pelvis still rising or sinking: left out, the level walk is truer.)"""
    moving = extended & (speed > WALKING_SPEED_M_S)
    if level_walk(pelvis, up, fps, moving) is not None:
        return moving
    pace = walking_pace(speed[extended])
    if np.isnan(pace):
        return moving
    return extended & (speed > max(MIN_WALKING_SPEED_M_S, WALKING_SHARE * pace))


def estimate_vertical(points: FloatArray, fps: float, hint: FloatArray | None = None,
                      where: str = "input") -> Vertical:
    """The vertical of a recording (see the module docstring).

    Parameters
    ----------
    points : ndarray of shape (N, 33, 3)
        Metres, gaps filled (not despiked: a per-coordinate median would depend on the
        sensor's orientation).
    fps : float
    hint : ndarray of shape (3,), optional
        The given up direction.
    where : str
        Input name for the warnings.
    """
    up, extended = body_axis(points)
    axis_up = up
    pelvis = midpoint(points, HIPS)
    speed = np.linalg.norm(derivative(frame_from_up(up).horizontal(pelvis), fps, 0.35), axis=1)
    moving = walking_frames(pelvis, up, fps, extended, speed)
    method = "body axis"
    for _ in range(2):  # the walking direction itself depends a little on the tilt
        levelled = level_walk(pelvis, up, fps, moving)
        if levelled is None:
            break
        up, method = levelled, "body axis + level walk"
    warnings = []
    angle = None
    if hint is not None:
        hint = _unit(np.asarray(hint, dtype=float))
        angle = angle_deg(up, hint)
        if angle > HINT_WARNING_DEG:
            warnings.append(
                f"{where}: the vertical found from the body is {angle:.0f} deg from the given "
                f"up axis; the body's is used (check --up or the calibration's up axis)")
    contact = floor_contact_s(points, up, fps)
    if contact < MIN_CONTACT_S:
        warnings.append(f"{where}: the feet are still on the floor for only {contact:.1f} s; "
                        "the floor height (and the pelvis height above it) is uncertain")
    return Vertical(up, method, hint, angle, angle_deg(up, axis_up), contact, warnings)
