"""Body signals for the Timed Up and Go: the building blocks (pure numpy/scipy).

Inputs are ``points`` of shape (N, 33, 3) in metres (NaN where missing). Signals are
expressed in a *gait frame*: the vertical (`analysis.vertical`) and the horizontal plane,
in which the walking direction is found from the data.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.ndimage import median_filter
from scipy.signal import savgol_filter

from analysis.errors import LandmarkError
from iaso.skeleton import Landmark
from iaso.stats import robust_sd

FloatArray = npt.NDArray[np.float64]

HIPS = (Landmark.LEFT_HIP, Landmark.RIGHT_HIP)
KNEES = (Landmark.LEFT_KNEE, Landmark.RIGHT_KNEE)
ANKLES = (Landmark.LEFT_ANKLE, Landmark.RIGHT_ANKLE)
SHOULDERS = (Landmark.LEFT_SHOULDER, Landmark.RIGHT_SHOULDER)
ELBOWS = (Landmark.LEFT_ELBOW, Landmark.RIGHT_ELBOW)
WRISTS = (Landmark.LEFT_WRIST, Landmark.RIGHT_WRIST)
FEET = (Landmark.LEFT_FOOT_INDEX, Landmark.RIGHT_FOOT_INDEX, Landmark.LEFT_HEEL,
        Landmark.RIGHT_HEEL)
HEAD = (Landmark.NOSE, Landmark.LEFT_EAR, Landmark.RIGHT_EAR)
#: Landmarks without which no TUG analysis is possible.
REQUIRED = (*HIPS, *KNEES, *ANKLES, *SHOULDERS)


def up_vector(up_axis: str) -> FloatArray:
    """Unit vector of an up axis such as ``"+z"`` or ``"-y"``; shape (3,)."""
    if len(up_axis) != 2 or up_axis[0] not in "+-" or up_axis[1] not in "xyz":
        raise ValueError(f"up axis must be one of +x,-x,+y,-y,+z,-z, got {up_axis!r}")
    v = np.zeros(3)
    v["xyz".index(up_axis[1])] = 1.0 if up_axis[0] == "+" else -1.0
    return v


def midpoint(points: FloatArray, landmarks: tuple[Landmark, ...]) -> FloatArray:
    """Mean of the available ``landmarks`` per frame; (N, 33, 3) -> (N, 3), NaN if none."""
    sel = points[:, list(landmarks)]
    ok = np.isfinite(sel).all(axis=-1)
    n = ok.sum(axis=1)
    total = np.where(ok[..., None], sel, 0.0).sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = total / n[:, None]
    out[n == 0] = np.nan
    return out


def fill_gaps(x: FloatArray) -> FloatArray:
    """Linear interpolation over NaN runs of a (N,) or (N, D) signal (edges held)."""
    x = np.array(x, dtype=float)
    flat = x.reshape(len(x), -1)
    t = np.arange(len(x))
    for j in range(flat.shape[1]):
        ok = np.isfinite(flat[:, j])
        if ok.sum() == 0:
            continue
        flat[:, j] = np.interp(t, t[ok], flat[ok, j])
    return flat.reshape(x.shape)


#: The derivative window of the signals' rates (speeds, pitch and height rates), seconds,
#: unless the recording's jitter asks for a longer one (`rate_window_s`).
RATE_WINDOW_S = 0.25
#: The noise (standard deviation, m/s) a landmark's speed may carry from its jitter: under
#: a third of the slowest "quiet" speed of the detectors (0.1 m/s).
RATE_NOISE_M_S = 0.03
#: The longest derivative window the jitter may ask for, seconds.
MAX_RATE_WINDOW_S = 0.7
#: Landmarks whose jitter `jitter_m` measures: the ones the signals are made of.
JITTER_LANDMARKS = (Landmark.NOSE, *SHOULDERS, *HIPS, *KNEES, *ANKLES)


def _window_frames(window_s: float, fps: float) -> int:
    return max(5, round(window_s * fps) | 1)


def smooth(x: FloatArray, fps: float, window_s: float = 0.25) -> FloatArray:
    """Savitzky-Golay smoothing (order 2) along axis 0 with a window of ``window_s``."""
    win = _window_frames(window_s, fps)
    if len(x) < win:
        return np.array(x, dtype=float)
    return savgol_filter(x, win, 2, axis=0, mode="interp")


def jitter_m(points: FloatArray) -> float:
    """The recording's landmark noise, metres: a robust standard deviation of the second
    differences of `JITTER_LANDMARKS` (each coordinate's MAD, the median over them, over
    sqrt(6), which is what independent noise of that deviation gives). Movement adds little
    at a walking pace (about 5 mm at 30 fps); 0 when under three frames are complete."""
    p = np.asarray(points, dtype=float)[:, list(JITTER_LANDMARKS)]
    d2 = p[2:] - 2 * p[1:-1] + p[:-2]
    d2 = d2[np.isfinite(d2).all(axis=(1, 2))]
    if not len(d2):
        return 0.0
    mad = robust_sd(d2, axis=0)
    return float(np.median(mad) / np.sqrt(6.0))


def runs(mask: npt.ArrayLike) -> list[tuple[int, int]]:
    """(first, end exclusive) of each run of True."""
    d = np.diff(np.concatenate([[0], np.asarray(mask, dtype=np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist(),
                    strict=True))


def long_runs(mask: npt.ArrayLike, shortest: int) -> list[tuple[int, int]]:
    """The `runs` of ``mask`` at least ``shortest`` frames long."""
    return [(a, b) for a, b in runs(mask) if b - a >= shortest]


def walking_pace(speed: FloatArray) -> float:
    """A person's own walking pace: the 90th percentile of a speed over its finite frames
    (m/s; NaN without any), against which a slow patient's frames are judged walking."""
    v = np.asarray(speed, dtype=float)
    v = v[np.isfinite(v)]
    return float(np.percentile(v, 90)) if len(v) else float("nan")


def rate_noise(jitter: float, fps: float, window_s: float) -> float:
    """The standard deviation that independent noise of ``jitter`` metres leaves in a rate
    (`derivative`: the window's least-squares slope) over ``window_s``; m/s."""
    k = _window_frames(window_s, fps)
    return jitter * fps * float(np.sqrt(12.0 / (k * (k * k - 1))))


def rate_window_s(jitter: float, fps: float) -> float:
    """The shortest derivative window, from `RATE_WINDOW_S` up to `MAX_RATE_WINDOW_S`, in
    which independent noise of ``jitter`` metres leaves a rate with a standard deviation of
    at most `RATE_NOISE_M_S` (`rate_noise`); seconds."""
    n = _window_frames(RATE_WINDOW_S, fps)
    while rate_noise(jitter, fps, n / fps) > RATE_NOISE_M_S and (n + 2) / fps <= MAX_RATE_WINDOW_S:
        n += 2
    return n / fps


def speed_less_noise(velocity: FloatArray, noise_m_s: float) -> FloatArray:
    """The magnitude (N,) of a velocity (N, D) whose every component carries noise of
    ``noise_m_s`` (`rate_noise`), less what that noise adds: sqrt(max(|v|^2 - D sd^2, 0)).
    A landmark standing still in noise otherwise reads a speed of some 1.6 sd (in 3D), and
    a threshold on it is crossed earlier on the way up and later on the way down."""
    v = np.asarray(velocity, dtype=float)
    return np.sqrt(np.maximum(np.sum(v * v, axis=1) - v.shape[1] * noise_m_s ** 2, 0.0))


def derivative(x: FloatArray, fps: float, window_s: float = RATE_WINDOW_S) -> FloatArray:
    """Smoothed time derivative (units per second) along axis 0."""
    win = _window_frames(window_s, fps)
    if len(x) < win:
        return np.gradient(x, axis=0) * fps
    return savgol_filter(x, win, 2, deriv=1, delta=1.0 / fps, axis=0, mode="interp")


def check_landmarks(points: FloatArray, where: str = "input") -> None:
    """Raise `LandmarkError` naming the landmarks that are missing in most frames."""
    if points.ndim != 3 or points.shape[1:] != (len(Landmark), 3):
        raise ValueError(f"points must have shape (N, 33, 3), got {points.shape}")
    present = np.isfinite(points).all(axis=-1).mean(axis=0)
    missing = [lm.column for lm in REQUIRED if present[lm] < 0.5]
    if missing:
        raise LandmarkError(
            f"{where}: landmark(s) {', '.join(missing)} missing in more than half of the "
            f"{len(points)} frames; TUG analysis needs hips, knees, ankles and shoulders"
        )


@dataclass
class GaitFrame:
    """Orthonormal frame of the walkway: ``up`` and two horizontal axes, all shape (3,)."""

    up: FloatArray
    h1: FloatArray
    h2: FloatArray

    def height(self, p: FloatArray) -> FloatArray:
        """Height along ``up`` of points (..., 3) -> (...)."""
        return p @ self.up

    def horizontal(self, p: FloatArray) -> FloatArray:
        """Horizontal coordinates of points (..., 3) -> (..., 2)."""
        return np.stack([p @ self.h1, p @ self.h2], axis=-1)


def frame_from_up(up: FloatArray) -> GaitFrame:
    """Any orthonormal frame whose third axis is ``up`` (3,)."""
    up = up / np.linalg.norm(up)
    seed = np.eye(3)[int(np.argmin(np.abs(up)))]
    h1 = np.cross(up, seed)
    h1 /= np.linalg.norm(h1)
    return GaitFrame(up, h1, np.cross(up, h1))


def leg_length(points: FloatArray) -> float:
    """Median hip-knee-ankle length over both legs and all frames, metres."""
    lengths = []
    for hip, knee, ankle in zip(HIPS, KNEES, ANKLES, strict=True):
        thigh = np.linalg.norm(points[:, hip] - points[:, knee], axis=-1)
        shank = np.linalg.norm(points[:, knee] - points[:, ankle], axis=-1)
        lengths.append(thigh + shank)
    all_len = np.concatenate(lengths)
    all_len = all_len[np.isfinite(all_len)]
    if len(all_len) == 0:
        raise LandmarkError("no frame with hip, knee and ankle of the same leg")
    return float(np.median(all_len))


def trunk_flexion_deg(pelvis: FloatArray, neck: FloatArray, up: FloatArray) -> FloatArray:
    """Angle between the pelvis->shoulder-centre line and the vertical, degrees; (N,)."""
    v = neck - pelvis
    n = np.linalg.norm(v, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.clip((v @ up) / n, -1.0, 1.0)
    return np.degrees(np.arccos(c))


def floor_height(points: FloatArray, frame: GaitFrame) -> float:
    """Height of the floor: median over frames of the lowest foot/ankle landmark."""
    low = frame.height(points[:, list((*ANKLES, *FEET))])
    low = np.nanmin(np.where(np.isfinite(low), low, np.inf), axis=1)
    low = low[np.isfinite(low)]
    if len(low) == 0:
        raise LandmarkError("no frame with an ankle or a foot landmark")
    return float(np.median(low))


def despike(x: FloatArray, fps: float, window_s: float = 0.2) -> FloatArray:
    """Running median along axis 0 (removes single-frame tracking glitches)."""
    size = max(3, round(window_s * fps) | 1)
    if x.ndim == 1:
        return median_filter(x, size=size, mode="nearest")
    return median_filter(x, size=(size,) + (1,) * (x.ndim - 1), mode="nearest")



def is_hip_centred(points: FloatArray, tol_m: float = 0.05) -> bool:
    """True when the pelvis never moves but the feet do: coordinates relative to the hips
    (MediaPipe world landmarks of a single camera), with no walking path in them.

    Parameters
    ----------
    points : ndarray of shape (N, 33, 3)
    """
    pelvis = midpoint(points, HIPS)
    feet = midpoint(points, ANKLES)
    ok = np.isfinite(pelvis).all(axis=1) & np.isfinite(feet).all(axis=1)
    if ok.sum() < 2:
        return False
    return bool(np.ptp(pelvis[ok], axis=0).max() < tol_m
                and np.ptp(feet[ok] - pelvis[ok], axis=0).max() > 6 * tol_m)
