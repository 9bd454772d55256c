"""Per-frame TUG signals of one recording (`TugSignals`), built from `analysis.signals`.

Pure numpy. The vertical is given (found from the recording by `analysis.vertical`); the
main walking axis is found from the pelvis path and points away from where the person
first sits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from analysis.errors import HipCentredError
from analysis.gait import feet
from analysis.signals import (
    ANKLES,
    ELBOWS,
    HIPS,
    RATE_WINDOW_S,
    SHOULDERS,
    WRISTS,
    GaitFrame,
    check_landmarks,
    derivative,
    despike,
    fill_gaps,
    floor_height,
    frame_from_up,
    is_hip_centred,
    jitter_m,
    leg_length,
    long_runs,
    midpoint,
    rate_noise,
    rate_window_s,
    smooth,
    speed_less_noise,
    trunk_flexion_deg,
)
from iaso.skeleton import Landmark

FloatArray = npt.NDArray[np.float64]

#: Relative pelvis height above which a person counts as upright (for the walking axis).
UPRIGHT_REL = 0.85
#: The ankle joint centre sits about this far above the floor.
ANKLE_HEIGHT_M = 0.07
#: The derivative window of the pelvis velocity over the floor (``velocity_xy``), seconds.
VELOCITY_WINDOW_S = 0.35


#: Shortest stretch without the person (seconds) that the analysis reports
#: (`analysis.tracking`) and in which no line orientation is read; a frame or two missing
#: is bridged by the regridding anyway.
UNTRACKED_MIN_S = 0.2


def _lines_seen(points: FloatArray, fps: float) -> npt.NDArray[np.bool_]:
    """Frames (N,) outside every stretch of at least `UNTRACKED_MIN_S` with a shoulder or
    a hip missing in ``points`` (N, 33, 3), as before a gap is filled."""
    missing = ~np.isfinite(points[:, list(SHOULDERS) + list(HIPS)]).all(axis=(1, 2))
    seen = np.ones(len(points), dtype=bool)
    for a, b in long_runs(missing, max(1, round(UNTRACKED_MIN_S * fps))):
        seen[a:b] = False
    return seen


@dataclass
class TugSignals:
    """Per-frame signals of one recording; arrays of shape (N,) unless noted.

    Attributes
    ----------
    time_s : seconds from the first frame.
    fps : frames per second.
    frame : the levelled walkway frame.
    leg_length_m : hip-knee-ankle length.
    height_m : pelvis height above the floor.
    height_rel : ``height_m`` over the standing pelvis height (leg + ankle height);
        about 1 standing, 0.5-0.75 sitting.
    pelvis_m : ndarray of shape (N, 3), pelvis (hip centre) in the coordinates of ``points``.
    pelvis_xy : ndarray of shape (N, 2), horizontal pelvis position.
    axis_xy : ndarray of shape (2,), unit vector of the main walking axis.
    path_m : pelvis position along ``axis_xy`` (grows away from the first seat).
    velocity_xy : ndarray of shape (N, 2), horizontal pelvis velocity, m/s.
    speed : horizontal pelvis speed, m/s.
    trunk_deg : trunk (pelvis to shoulder centre) angle from the vertical, degrees.
    trunk_pitch_deg : the same, signed, in the vertical plane of the walking axis
        (positive leaning towards +axis, i.e. forward for someone seated on the chair).
    head_path_m : head (nose, else shoulder centre) position along the walking axis.
    head_speed : 3D head speed, m/s, less what the landmarks' jitter adds to it
        (`analysis.signals.speed_less_noise`).
    head_height_m : head height above the floor.
    line_dev_deg : angle, 0-90, between the shoulder line and the horizontal
        perpendicular to the walking axis: 0 facing along the walkway (either way), 90
        side-on. Invariant to left/right swaps of the skeleton.
    hip_line_dev_deg : the same for the hip line.
    body_heading_deg : unwrapped heading of the body's forward normal (hips and shoulders).
    rotation_deg : unwrapped orientation of the shoulder and hip lines about the vertical
        (their mean, taken modulo 180 degrees so that it is blind to left/right swaps and to
        a sensor that mirrors a person walking away); its rate is how fast the body turns.
    feet_xy : ndarray of shape (N, 2, 2), horizontal ankle positions (left, right).
    floor_points_m : ndarray of shape (N, 33, 3), the (despiked, gap-filled) landmarks in
        the levelled frame: x, y horizontal, z height above the floor (for the gait
        parameters and the joint angles, whose up axis is then +z).
    feet_seen : ndarray of shape (N,), bool: both feet (heel or ankle, and toe) were
        tracked in the frame, not filled across a gap (`analysis.gait` counts no step
        across a gap).
    lines_seen : ndarray of shape (N,), bool: the frame is not in a stretch of at least
        `UNTRACKED_MIN_S` with a shoulder or a hip missing (filled across it, the line
        orientations there are the straight lines'; `analysis.events` finds no turn onset
        in them).
    elbow_speed : the faster elbow's 3D speed, m/s, less what the jitter adds to it (the
        arms start the sit-to-stand, pushing on the armrests or the thighs); NaN without
        elbows.
    wrists_m : ndarray of shape (N, 2, 3), the two wrists (smoothed, followed through left
        and right swaps) in the coordinates of ``points``; NaN without wrists.
    jitter_m : the landmarks' noise (`analysis.signals.jitter_m`).
    rate_window_s : the derivative window of the rates (`rate`, ``head_speed``), longer
        than `analysis.signals.RATE_WINDOW_S` where the jitter asks for it
        (`analysis.signals.rate_window_s`).
    """

    time_s: FloatArray
    fps: float
    frame: GaitFrame
    leg_length_m: float
    height_m: FloatArray
    height_rel: FloatArray
    pelvis_m: FloatArray
    pelvis_xy: FloatArray
    axis_xy: FloatArray
    path_m: FloatArray
    velocity_xy: FloatArray
    speed: FloatArray
    trunk_deg: FloatArray
    trunk_pitch_deg: FloatArray
    head_path_m: FloatArray
    head_speed: FloatArray
    head_height_m: FloatArray
    line_dev_deg: FloatArray
    hip_line_dev_deg: FloatArray
    body_heading_deg: FloatArray
    rotation_deg: FloatArray
    feet_xy: FloatArray
    floor_points_m: FloatArray
    feet_seen: npt.NDArray[np.bool_]
    lines_seen: npt.NDArray[np.bool_]
    elbow_speed: FloatArray
    wrists_m: FloatArray
    jitter_m: float = 0.0
    rate_window_s: float = RATE_WINDOW_S

    def __len__(self) -> int:
        return len(self.time_s)

    def rate(self, x: FloatArray) -> FloatArray:
        """Time derivative of a signal of this recording (units per second), over
        ``rate_window_s``."""
        return derivative(x, self.fps, self.rate_window_s)

    @property
    def axis_m(self) -> FloatArray:
        """The walking axis as a 3D unit vector in the coordinates of ``points``; (3,)."""
        return self.axis_xy[0] * self.frame.h1 + self.axis_xy[1] * self.frame.h2

    @property
    def forward_velocity(self) -> FloatArray:
        """Pelvis velocity along the walking axis, m/s; (N,)."""
        return self.velocity_xy @ self.axis_xy


    @property
    def rotation_rate_deg_s(self) -> FloatArray:
        """How fast the body turns about the vertical, degrees per second; (N,)."""
        return np.abs(self.rate(self.rotation_deg))


def compute_signals(points: FloatArray, up: FloatArray, fps: float,
                    where: str = "input", jitter: float | None = None,
                    window_s: float | None = None) -> TugSignals:
    """All TUG signals of a recording.

    Parameters
    ----------
    points : ndarray of shape (N, 33, 3)
        Metres, NaN where missing, sampled regularly at ``fps``.
    up : ndarray of shape (3,)
        The vertical (`analysis.vertical.estimate_vertical`).
    fps : float
        Frame rate.
    where : str
        Name of the input, for error messages.
    jitter : float, optional
        The landmarks' noise (metres) that sets the rates' window; by default measured on
        ``points`` (`analysis.signals.jitter_m`).
    window_s : float, optional
        The rates' derivative window, seconds, instead of the one the jitter asks for
        (`analysis.signals.rate_window_s`).
    """
    points = np.asarray(points, dtype=float)
    check_landmarks(points, where)
    if is_hip_centred(points):
        raise HipCentredError(
            f"{where}: the pelvis does not move while the feet do: these are hip-centred "
            "landmarks (MediaPipe world landmarks of a single camera), with no walking path; "
            "a TUG needs positions in a room frame (a calibrated recording)")
    jitter = jitter_m(points) if jitter is None else jitter
    window = rate_window_s(jitter, fps) if window_s is None else window_s
    pts = fill_gaps(despike(points, fps))
    pelvis, neck = midpoint(pts, HIPS), midpoint(pts, SHOULDERS)
    head = midpoint(pts, (Landmark.NOSE,))
    head = np.where(np.isfinite(head), head, neck)
    legs = leg_length(pts)
    stand_h = legs + ANKLE_HEIGHT_M
    frame = frame_from_up(np.asarray(up, dtype=float))
    floor = floor_height(pts, frame)
    height = smooth(frame.height(pelvis) - floor, fps)
    xy = smooth(frame.horizontal(pelvis), fps)
    axis = _walk_axis(xy, height / stand_h > UPRIGHT_REL)
    axis3 = axis[0] * frame.h1 + axis[1] * frame.h2  # = TugSignals.axis_m
    vel = derivative(frame.horizontal(pelvis), fps, VELOCITY_WINDOW_S)
    trunk = neck - pelvis
    elbows, wrists = _tracked_pair(pts, ELBOWS), _tracked_pair(pts, WRISTS)
    return TugSignals(
        time_s=np.arange(len(points)) / fps, fps=fps, frame=frame, leg_length_m=legs,
        height_m=height, height_rel=height / stand_h, pelvis_m=smooth(pelvis, fps),
        pelvis_xy=xy, axis_xy=axis,
        path_m=xy @ axis, velocity_xy=vel, speed=np.linalg.norm(vel, axis=1),
        trunk_deg=smooth(trunk_flexion_deg(pelvis, neck, frame.up), fps),
        trunk_pitch_deg=smooth(np.degrees(np.arctan2(trunk @ axis3, trunk @ frame.up)), fps),
        head_path_m=smooth(head @ axis3, fps),
        head_speed=speed_less_noise(derivative(head, fps, window),
                                    rate_noise(jitter, fps, window)),
        head_height_m=smooth(frame.height(head) - floor, fps),
        line_dev_deg=smooth(_line_dev(pts, SHOULDERS, frame, axis), fps),
        hip_line_dev_deg=smooth(_line_dev(pts, HIPS, frame, axis), fps),
        body_heading_deg=_body_heading(pts, frame, fps),
        rotation_deg=_rotation(pts, frame, fps),
        feet_xy=frame.horizontal(pts[:, list(ANKLES)]),
        floor_points_m=np.concatenate([frame.horizontal(pts),
                                       (frame.height(pts) - floor)[..., None]], axis=-1),
        feet_seen=np.isfinite(np.concatenate(feet(points), axis=1)).all(axis=(1, 2)),
        lines_seen=_lines_seen(points, fps),
        elbow_speed=(np.full(len(pts), np.nan) if elbows is None
                     else _faster_speed(elbows, fps, jitter, window)),
        wrists_m=np.full((len(pts), 2, 3), np.nan) if wrists is None else smooth(wrists, fps),
        jitter_m=jitter, rate_window_s=window,
    )


def _tracked_pair(pts: FloatArray, pair: tuple[Landmark, Landmark]) -> FloatArray | None:
    """A left/right pair of landmarks (N, 2, 3), each followed from frame to frame: where
    the two are nearer to the previous frame's the other way round (the skeleton's left and
    right swapped), they are swapped back; None where either was never tracked. A frame is
    swapped where an odd number of the steps up to it cross over (swapping both frames of
    a step leaves its distances as they were)."""
    x = np.array(pts[:, list(pair)], dtype=float)
    if not np.isfinite(x).all():
        return None
    kept = np.linalg.norm(x[1:] - x[:-1], axis=2).sum(axis=1)
    crossed = np.linalg.norm(x[1:, ::-1] - x[:-1], axis=2).sum(axis=1)
    odd = np.concatenate([[False], np.cumsum(crossed < kept) % 2 == 1])
    x[odd] = x[odd][:, ::-1]
    return x


def _faster_speed(x: FloatArray, fps: float, jitter: float, window: float) -> FloatArray:
    """The faster of a tracked pair's (N, 2, 3) speeds (N,), less what the jitter adds
    (`speed_less_noise`)."""
    v = derivative(x, fps, window)
    noise = rate_noise(jitter, fps, window)
    return np.maximum(speed_less_noise(v[:, 0], noise), speed_less_noise(v[:, 1], noise))


def _walk_axis(xy: FloatArray, upright: npt.NDArray[np.bool_]) -> FloatArray:
    """Main horizontal axis of travel, pointing away from the first sitting position."""
    p = xy[upright] if upright.sum() >= 10 else xy
    centred = p - p.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    axis = vt[0]
    first_up = int(np.argmax(upright)) if upright.any() else 1
    start = xy[: max(1, first_up)].mean(axis=0)
    if (p.mean(axis=0) - start) @ axis < 0:
        axis = -axis
    return axis


def _line_dev(pts: FloatArray, pair: tuple[Landmark, Landmark], frame: GaitFrame,
              axis: FloatArray) -> FloatArray:
    v = frame.horizontal(pts[:, pair[0]] - pts[:, pair[1]])
    lateral = np.array([-axis[1], axis[0]])
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.abs(v @ lateral) / np.linalg.norm(v, axis=1)
    return np.degrees(np.arccos(np.clip(c, 0.0, 1.0)))


def _rotation(pts: FloatArray, frame: GaitFrame, fps: float) -> FloatArray:
    """Unwrapped mean orientation (degrees, modulo 180 before unwrapping) of the shoulder
    and hip lines in the horizontal plane; (N,)."""
    total = np.zeros(len(pts), dtype=complex)
    for pair in (SHOULDERS, HIPS):
        v = frame.horizontal(pts[:, pair[0]] - pts[:, pair[1]])
        z = (v[:, 0] + 1j * v[:, 1]) ** 2  # doubling the angle folds a line's two directions
        with np.errstate(invalid="ignore", divide="ignore"):
            z = z / np.abs(z)
        total += np.where(np.isfinite(z), z, 0.0)
    ang = np.angle(total)
    ok = np.abs(total) > 1e-9
    if ok.sum() < 2:
        return np.zeros(len(pts))
    t = np.arange(len(pts))
    ang = np.interp(t, t[ok], np.unwrap(ang[ok]))
    return np.degrees(smooth(ang, fps)) / 2.0


def _body_heading(pts: FloatArray, frame: GaitFrame, fps: float) -> FloatArray:
    """Unwrapped heading (degrees) of the body's forward normal in the horizontal plane."""
    lr = (midpoint(pts, (Landmark.LEFT_HIP, Landmark.LEFT_SHOULDER))
          - midpoint(pts, (Landmark.RIGHT_HIP, Landmark.RIGHT_SHOULDER)))
    f2 = frame.horizontal(np.cross(lr, frame.up))
    ang = np.unwrap(np.arctan2(f2[:, 1], f2[:, 0]))
    return np.degrees(smooth(ang, fps))
