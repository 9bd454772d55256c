"""Views of unsynchronised cameras brought to the same instant (pure numpy).

Cameras that are not hardware-triggered (the robot's two USB cameras) expose at their own
moments: the frames paired into one instant (`capture.sync`) lie up to half a frame period
apart, and a body part moving at 2 m/s moves 3 cm in 16 ms at 30 fps. Triangulating views
of different moments puts the point somewhere between them, off each ray.

Every frame's capture time is known, so each camera's 2D landmarks (and its world
landmarks, for the single-view fills) are interpolated linearly to the instant's time from
the camera's two frames around it: offline (`align_to_instants`, ``iaso process``) from the
frames before and after, live (`LiveAligner`, ``iaso record`` and the robot's fuser node)
from the previous frame and the current one. A landmark is left as captured (the nearest frame) when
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
#: Frames of a camera moved per step of `align_to_instants` (bounds its working memory).
FRAMES_PER_BLOCK = 1000
MIRROR = np.asarray(MIRROR_PERMUTATION)


def max_gap_for(fps: float) -> float:
    """The ``max_gap_s`` the capture paths use at ``fps``: 1.5 frame periods, so that two
    consecutive frames interpolate and a dropped frame between them does not."""
    return 1.5 / fps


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
                      max_jump_px: float = 150.0, in_place: bool = False) -> TimeAligned:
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
    in_place : bool
        Move the views inside ``keypoints`` and ``world`` (writable ndarrays; world may be
        float32, as MediaPipe gives it, and is computed in float64 and stored back), which
        the result then holds: a long take is not copied.

    Returns
    -------
    TimeAligned

    Views are moved `FRAMES_PER_BLOCK` frames at a time, so the working memory does not
    grow with the take.
    """
    t = np.asarray(times_s, dtype=np.float64)
    if in_place:
        kp, wl = keypoints, world
        if not (isinstance(kp, np.ndarray) and isinstance(wl, np.ndarray)
                and kp.dtype == np.float64 and wl.dtype.kind == "f"):
            raise ValueError("in_place needs float64 keypoints and floating world ndarrays")
    else:
        kp = np.array(keypoints, dtype=np.float64)
        wl = np.array(world, dtype=np.float64)
    inst = np.asarray(instants_s, dtype=np.float64)
    C, F = t.shape
    if kp.shape[:2] != (C, F) or wl.shape != kp.shape or inst.shape != (F,):
        raise ValueError(f"times {t.shape}, keypoints {kp.shape}, world {wl.shape} and "
                         f"instants {inst.shape} do not agree (C, F) / (C, F, 33, 3) / (F,)")
    _check_limits(max_gap_s, max_jump_px)
    offsets = np.full(C, np.nan)
    moved = np.zeros(C, dtype=np.int64)
    for c in range(C):
        have = np.flatnonzero(np.isfinite(t[c]))
        if have.size:
            offsets[c] = float(np.median(t[c, have] - inst[have]))
            moved[c] = _align_camera(t[c, have], kp[c], wl[c], have, inst[have], max_gap_s,
                                     max_jump_px)
    return TimeAligned(kp, wl, offsets, moved)


def _check_limits(max_gap_s: float, max_jump_px: float) -> None:
    if not max_gap_s > 0 or not max_jump_px > 0:
        raise ValueError(f"max_gap_s and max_jump_px must be > 0, got {max_gap_s}, "
                         f"{max_jump_px}")


def _align_camera(tc: FloatArray, kp: FloatArray, wl: FloatArray, have: npt.NDArray[np.int64],
                  at: FloatArray, max_gap_s: float, max_jump_px: float) -> int:
    """Move one camera's frames ``kp``, ``wl`` (F, 33, 3), in place, at rows ``have`` (M,)
    captured at ``tc`` (M,), to the times ``at`` (M,); returns the landmark views moved."""
    k = np.arange(tc.size)
    # The other frame around each instant: the next one when this frame was captured
    # before the instant, the previous one when after it.
    late = tc > at
    other = np.where(late, k - 1, k + 1)
    exists = (other >= 0) & (other < tc.size)
    other = np.clip(other, 0, tc.size - 1)
    first, second = np.where(late, other, k), np.where(late, k, other)
    ok = exists & (tc != at)
    moved, carry = 0, None
    for lo in range(0, tc.size, FRAMES_PER_BLOCK):
        part = slice(lo, lo + FRAMES_PER_BLOCK)
        a, b = first[part], second[part]
        ka, kb = kp[have[a]], kp[have[b]]
        wa, wb = wl[have[a]].astype(np.float64), wl[have[b]].astype(np.float64)
        if carry is not None:  # the row before the block has been moved: use its capture
            before = a == lo - 1
            ka[before], wa[before] = carry
        own_k, own_w = kp[have[part]], wl[have[part]].astype(np.float64)
        got_k, got_w, n = _between(tc[a], tc[b], ka, kb, wa, wb, at[part], own_k, own_w,
                                   ok[part], max_gap_s, max_jump_px)
        carry = own_k[-1], own_w[-1]
        kp[have[part]], wl[have[part]] = got_k, got_w
        moved += n
    return moved


def _between(t0, t1, ka, kb, wa, wb, at, kp, wl, ok, max_gap_s: float, max_jump_px: float):
    """Landmarks at ``at`` (M,) from frames a (times ``t0``, landmarks ``ka``, ``wa``) and
    b (``t1``, ``kb``, ``wb``) around it, where ``ok`` and the checks of the module doc
    allow; elsewhere ``kp``, ``wl`` as captured. (keypoints, world, views moved)."""
    span = t1 - t0
    ok = ok & (span > 0) & (span <= max_gap_s) & (t0 <= at) & (at <= t1)
    w = np.where(ok, (at - t0) / np.where(span > 0, span, 1.0), 0.0)[:, None, None]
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
    wxyz = wa * (1 - w) + wb * w
    wsel = sel & np.isfinite(wxyz).all(axis=-1)
    return out, np.where(wsel[..., None], wxyz, wl), int(sel.sum())


class LiveAligner:
    """`align_to_instants` as the instants come (live 3D), without waiting for frames.

    An instant's time is its earliest frame's (`capture.sync`), so every other camera's
    frame was captured after it: it is moved back from that camera's previous frame, which
    has already arrived. Same checks as offline; the first frame of a camera, and one after
    a gap longer than ``max_gap_s``, stay as captured.
    """

    def __init__(self, max_gap_s: float, max_jump_px: float = 150.0):
        _check_limits(max_gap_s, max_jump_px)
        self.max_gap_s, self.max_jump_px = max_gap_s, max_jump_px
        self._last: dict[int, tuple[float, FloatArray, FloatArray]] = {}
        self.moved: dict[int, int] = {}

    def align(self, time_s: float, views: dict[int, tuple[float, FloatArray, FloatArray]]
              ) -> dict[int, tuple[FloatArray, FloatArray]]:
        """Views ``{camera: (capture time, keypoints (33, 3), world (33, 3))}`` of one
        instant, moved to ``time_s``: ``{camera: (keypoints, world)}``."""
        out = {}
        for cam, (t, kp, wl) in views.items():
            kp, wl = np.asarray(kp, dtype=np.float64), np.asarray(wl, dtype=np.float64)
            prev = self._last.get(cam)
            self._last[cam] = (t, kp, wl)
            if prev is None or t <= time_s:
                out[cam] = (kp, wl)
                continue
            t0, ka, wa = prev
            got_kp, got_wl, n = _between(np.array([t0]), np.array([t]), ka[None], kp[None],
                                         wa[None], wl[None], np.array([time_s]), kp[None],
                                         wl[None], np.array([True]), self.max_gap_s,
                                         self.max_jump_px)
            self.moved[cam] = self.moved.get(cam, 0) + n
            out[cam] = (got_kp[0], got_wl[0])
        return out
