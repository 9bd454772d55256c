"""Views of unsynchronised cameras brought to the same instant (offline, pure numpy).

Cameras that are not hardware-triggered (the robot's two USB cameras) expose at their own
moments: the frames paired into one instant (`capture.sync`) lie up to half a frame period
apart, and a body part moving at 2 m/s moves 3 cm in 16 ms at 30 fps. Triangulating views
of different moments puts the point somewhere between them, off each ray.

Offline every frame's capture time is known, so each camera's 2D landmarks (and its world
landmarks, for the single-view fills) are interpolated linearly to the instant's time from
the camera's two frames around it. A landmark is left as captured (the nearest frame) when
its two frames are too far apart in time (a dropped frame), when the detector swapped left
and right between them (the landmark and its mirror moved less than half as far in total
if exchanged), or when it jumped more than ``max_jump_px`` (a glitch): interpolating would
invent a point between two different body parts. Synchronised cameras (all offsets zero)
come out unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from iaso.skeleton import MIRROR_PERMUTATION

FloatArray = npt.NDArray[np.float64]
MIRROR = np.asarray(MIRROR_PERMUTATION)


@dataclass(frozen=True)
class TimeAligned:
    """What `align_to_instants` returns.

    keypoints, world : ndarrays of the input shapes (C, F, 33, 3), views at the instants.
    offsets_s : ndarray of shape (C,), median capture time minus instant time per camera
        (NaN for a camera without frames).
    interpolated : ndarray of shape (C,), int, landmark views moved to the instant.
    """

    keypoints: FloatArray
    world: FloatArray
    offsets_s: FloatArray
    interpolated: npt.NDArray[np.int64]


def align_to_instants(times_s: npt.ArrayLike, keypoints: npt.ArrayLike, world: npt.ArrayLike,
                      instants_s: npt.ArrayLike, *, max_gap_s: float,
                      max_jump_px: float = 150.0) -> TimeAligned:
    """Interpolate each camera's landmarks to the instants' times.

    Parameters
    ----------
    times_s : array-like of shape (C, F)
        Capture time of the frame each camera contributes to each instant; NaN where the
        camera is absent from the instant.
    keypoints : array-like of shape (C, F, 33, 3)
        Pixel x, pixel y, visibility, NaN where not seen.
    world : array-like of shape (C, F, 33, 3)
        MediaPipe world landmarks (metres) of the same frames.
    instants_s : array-like of shape (F,)
        The time each instant's 3D is placed at (non-decreasing).
    max_gap_s : float
        Two frames further apart than this are not interpolated between (use about 1.5
        frame periods: a dropped frame in between leaves the nearest frame as it is).
    max_jump_px : float
        A landmark that moved more than this between the two frames keeps its nearest
        frame's value (a foot swinging at 4 m/s, 3 m from a 1400 px focal length camera at
        30 fps, moves about 60 px).

    Returns
    -------
    TimeAligned
    """
    t = np.asarray(times_s, dtype=np.float64)
    kp = np.array(keypoints, dtype=np.float64)
    wl = np.array(world, dtype=np.float64)
    inst = np.asarray(instants_s, dtype=np.float64)
    C, F = t.shape
    if kp.shape[:2] != (C, F) or wl.shape != kp.shape or inst.shape != (F,):
        raise ValueError(f"times {t.shape}, keypoints {kp.shape}, world {wl.shape} and "
                         f"instants {inst.shape} do not agree (C, F) / (C, F, 33, 3) / (F,)")
    if not max_gap_s > 0 or not max_jump_px > 0:
        raise ValueError(f"max_gap_s and max_jump_px must be > 0, got {max_gap_s}, "
                         f"{max_jump_px}")
    out_kp, out_wl = kp.copy(), wl.copy()
    offsets = np.full(C, np.nan)
    moved = np.zeros(C, dtype=np.int64)
    for c in range(C):
        have = np.flatnonzero(np.isfinite(t[c]))
        if have.size:
            offsets[c] = float(np.median(t[c, have] - inst[have]))
            out_kp[c, have], out_wl[c, have], moved[c] = _align_camera(
                t[c, have], kp[c, have], wl[c, have], inst[have], max_gap_s, max_jump_px)
    return TimeAligned(out_kp, out_wl, offsets, moved)


def _align_camera(tc: FloatArray, kp: FloatArray, wl: FloatArray, at: FloatArray,
                  max_gap_s: float, max_jump_px: float) -> tuple[FloatArray, FloatArray, int]:
    """One camera's frames (M,), (M, 33, 3) x 2 moved to the times ``at`` (M,): aligned
    keypoints, world landmarks and the number of landmark views moved."""
    k = np.arange(tc.size)
    # The other frame around each instant: the next one when this frame was captured
    # before the instant, the previous one when after it.
    late = tc > at
    other = np.where(late, k - 1, k + 1)
    exists = (other >= 0) & (other < tc.size)
    other = np.clip(other, 0, tc.size - 1)
    first, second = np.where(late, other, k), np.where(late, k, other)
    t0, t1 = tc[first], tc[second]
    span = t1 - t0
    ok = exists & (tc != at) & (span > 0) & (span <= max_gap_s) & (t0 <= at) & (at <= t1)
    w = np.where(ok, (at - t0) / np.where(span > 0, span, 1.0), 0.0)[:, None, None]
    ka, kb = kp[first], kp[second]
    jump = np.linalg.norm(kb[..., :2] - ka[..., :2], axis=-1)
    # a left/right swap between the two frames: the pair (landmark, mirror) moves less than
    # half as far in total when exchanged (a common motion of both never looks crossed, and
    # two landmarks nearly on top of each other, as the knees seen from the side, are not
    # called swapped by their jitter; NaN comparisons are False)
    cross = np.linalg.norm(kb[..., :2] - ka[:, MIRROR, :2], axis=-1)
    crossed = cross + cross[:, MIRROR] < 0.5 * (jump + jump[:, MIRROR])
    sel = ok[:, None] & (jump <= max_jump_px) & ~crossed
    out = kp.copy()
    out[..., :2] = np.where(sel[..., None], ka[..., :2] * (1 - w) + kb[..., :2] * w,
                            kp[..., :2])
    out[..., 2] = np.where(sel, np.minimum(ka[..., 2], kb[..., 2]), kp[..., 2])
    wxyz = wl[first] * (1 - w) + wl[second] * w
    wsel = sel & np.isfinite(wxyz).all(axis=-1)
    return out, np.where(wsel[..., None], wxyz, wl), int(sel.sum())
