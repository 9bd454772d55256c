"""Robust triangulation of MediaPipe landmarks: swaps fixed, outlier views dropped, joints
seen by one camera filled.

Per synchronised frame (live, F = 1) or whole recording (offline), batched over frames and
landmarks; the only Python loops run over the few camera subsets and swap patterns.

1. Views below ``min_visibility`` are not used (as `triangulation.landmarks`).
2. Left/right swaps (`triangulation.swaps`): cameras whose left and right landmarks are
   exchanged in a frame are detected and mirrored back before anything else.
3. Outlier views: for every landmark all subsets of >= 2 usable views are triangulated
   (visibility-weighted DLT); the largest subset whose largest reprojection error is at most
   ``max_reprojection_px`` is kept; between subsets of that size the one whose point also
   reprojects best into the views left out wins (capped errors summed over all usable
   views, as MSAC scores a RANSAC hypothesis). This is the consensus idea of Pose2Sim's
   view dropping and FreeMoCap's subset rejection, exhaustive because C <= 4 gives at most
   11 subsets. Landmarks without such a subset are missing.
4. Faces seen from behind (`triangulation.facing`): MediaPipe draws a face on the back of
   a head; cameras behind the person (by the triangulated torso) lose their nose, eyes and
   mouth views, and those landmarks are triangulated again from the others.
5. Single view (`triangulation.single_view`): a missing landmark that one camera still sees
   is placed from that camera's MediaPipe world landmarks, fitted to the frame's
   triangulated joints; it gets ``ncams = 1`` and ``err_px = NaN`` (one view measures no
   reprojection error) and ``single_view = True``.

``err_px``, ``ncams``, ``view_err_px`` and ``used`` are computed by
`triangulation.landmarks.summarise` from the final points and the views actually used,
through the full camera model (with distortion), against the swap-corrected keypoints.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from itertools import combinations

import numpy as np
import numpy.typing as npt

from iaso.dlt import triangulate
from iaso.errors import UsageError, require_positive, require_unit
from iaso.rig import Rig
from iaso.skeleton import N_LANDMARKS
from triangulation.facing import FACE, facing_cosine
from triangulation.landmarks import Triangulated, check_keypoints, summarise, usable_views
from triangulation.single_view import fill_from_world
from triangulation.swaps import SWAP_GROUPS, apply_swaps, detect_swaps, pinhole_errors

#: Cap, in multiples of ``max_reprojection_px``, on one view's error in a subset's support.
SUPPORT_CAP = 6.0
#: Frames per pass of `triangulate_robust` (bounds its memory on long takes).
FRAMES_PER_BLOCK = 1000
#: Points per consensus batch (6 pair subsets x 4 cameras x this many stay ~100 MB).
CONSENSUS_CHUNK = 100_000
FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True)
class RobustSettings:
    """Typed settings of `triangulate_robust`.

    min_visibility : views below this MediaPipe visibility are not used.
    max_reprojection_px : largest reprojection error (pixels) a kept view may have.
    weighted : weight each view's DLT rows by its visibility.
    fix_swaps : detect and correct left/right swapped cameras.
    swap_truncate_px : cap on one view's error in the swap cost (pixels).
    swap_margin : relative cost reduction a swap must bring to be applied.
    face_behind_cosine : cameras whose direction from the person makes a cosine below this
        with the body's forward direction see the back: their nose, eyes and mouth are not
        used (None: use them).
    fill_single_view : fill landmarks seen by one camera from its world landmarks.
    single_view_min_common : fewest triangulated joints to fit the world landmarks to.
    single_view_max_rms_m : largest residual (metres) of that fit for it to be used.
    """

    min_visibility: float = 0.5
    max_reprojection_px: float = 10.0
    weighted: bool = True
    fix_swaps: bool = True
    swap_truncate_px: float = 30.0
    swap_margin: float = 0.25
    face_behind_cosine: float | None = -0.2
    fill_single_view: bool = True
    single_view_min_common: int = 6
    single_view_max_rms_m: float = 0.12

    def __post_init__(self) -> None:
        require_unit(self, ("min_visibility",))
        require_positive(self, ("max_reprojection_px", "swap_truncate_px",
                                "single_view_max_rms_m"))
        if not 0.0 <= self.swap_margin < 1.0:
            raise UsageError(f"swap_margin must be in [0, 1), got {self.swap_margin}")
        if self.single_view_min_common < 3:
            raise UsageError(
                f"single_view_min_common must be at least 3, got {self.single_view_min_common}")


@dataclass(frozen=True)
class RobustResult(Triangulated):
    """`Triangulated` plus what the robust steps did.

    swapped : ndarray of shape (C, F), bool
        Cameras whose left/right landmarks (of any body part) were exchanged back.
    single_view : ndarray of shape (F, L), bool
        Landmarks filled from one camera's world landmarks (``ncams == 1`` there).
    camera_names : tuple of str, length C
    swapped_parts : ndarray of shape (G, C, F), bool
        The same per `triangulation.swaps.SWAP_GROUPS` body part (torso, arms, legs).
    """

    swapped: BoolArray
    single_view: BoolArray
    camera_names: tuple[str, ...] = ()
    swapped_parts: BoolArray | None = None

    def unswapped(self, keypoints: npt.ArrayLike) -> FloatArray:
        """``keypoints`` (C, F, 33, 3) as this result triangulated them: the left/right swaps
        it found undone (the same array when there were none)."""
        if self.swapped_parts is None or not self.swapped_parts.any():
            return keypoints
        return apply_swaps(keypoints, self.swapped_parts)

    @property
    def swaps_per_camera(self) -> dict[str, int]:
        """Number of frames corrected, per camera name."""
        return {n: int(s) for n, s in zip(self.camera_names, self.swapped.sum(axis=1),
                                          strict=True)}


def _check_inputs(rig: Rig, keypoints: FloatArray, world: npt.ArrayLike | None):
    """Keypoints as float64 and world as given (float32 is converted block by block)."""
    kp = check_keypoints(rig, keypoints, N_LANDMARKS)
    if len(rig) < 2:
        raise ValueError(f"robust triangulation needs at least 2 cameras, the rig has {len(rig)}")
    if world is None:
        return kp, None
    wl = world if isinstance(world, np.ndarray) else np.asarray(world, dtype=np.float64)
    if wl.shape != kp.shape:
        raise ValueError(f"world must have the shape of keypoints {kp.shape}, got {wl.shape}")
    return kp, wl


def consensus_subsets(projections: FloatArray, points_2d: FloatArray, weights: FloatArray,
                      max_reprojection_px: float) -> tuple[FloatArray, BoolArray]:
    """Triangulate every point from its largest consistent subset of views.

    A subset qualifies when each of its views reprojects within ``max_reprojection_px``.
    Among the qualifying subsets of the largest size, the one best supported by all usable
    views wins: the lowest sum of reprojection errors over every usable view, each capped
    at ``SUPPORT_CAP * max_reprojection_px`` (MSAC-like scoring; a pair that agrees by
    accident is beaten by the pair the left-out views also point to).

    Parameters
    ----------
    projections : ndarray of shape (C, 3, 4)
    points_2d : ndarray of shape (C, N, 2), undistorted pixels
    weights : ndarray of shape (C, N); 0 for views not to use
    max_reprojection_px : float

    Returns
    -------
    points : ndarray of shape (N, 3); NaN where no subset of >= 2 views qualifies
    used : ndarray of shape (C, N), bool
    """
    P = np.asarray(projections, dtype=np.float64)
    x = np.asarray(points_2d, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    C, N = w.shape
    if N > CONSENSUS_CHUNK:  # bound the memory of the stacked subsets on long takes
        parts = [consensus_subsets(P, x[:, i:i + CONSENSUS_CHUNK], w[:, i:i + CONSENSUS_CHUNK],
                                   max_reprojection_px) for i in range(0, N, CONSENSUS_CHUNK)]
        return (np.concatenate([p for p, _ in parts]),
                np.concatenate([u for _, u in parts], axis=1))
    usable = (w > 0) & np.isfinite(x).all(-1)
    cap = SUPPORT_CAP * max_reprojection_px
    points = np.full((N, 3), np.nan)
    used = np.zeros((C, N), dtype=bool)
    best_cost = np.full(N, np.inf)
    for size in range(C, 1, -1):
        done = np.isfinite(points).all(-1)
        # every subset of this size in one DLT call: (subset, point) pairs side by side
        subsets, pairs = [], []
        for subset in combinations(range(C), size):
            sel = np.zeros(C, dtype=bool)
            sel[list(subset)] = True
            idx = np.flatnonzero(usable[sel].all(axis=0) & ~done)
            if idx.size:
                subsets.append(sel)
                pairs.append(idx)
        if not pairs:
            continue
        idx_all = np.concatenate(pairs)
        sel_all = np.concatenate([np.repeat(sel[:, None], len(i), axis=1)
                                  for sel, i in zip(subsets, pairs, strict=True)], axis=1)
        X = triangulate(P, x[:, idx_all], np.where(sel_all, w[:, idx_all], 0.0))
        err = pinhole_errors(P, X, x[:, idx_all])  # (C, n), every view
        cost = np.where(usable[:, idx_all], np.minimum(np.nan_to_num(err, nan=cap), cap),
                        0.0).sum(axis=0)
        fits = np.where(sel_all, err, 0.0).max(axis=0) <= max_reprojection_px
        start = 0
        for sel, idx in zip(subsets, pairs, strict=True):
            part = slice(start, start + len(idx))
            start += len(idx)
            better = fits[part] & (cost[part] < best_cost[idx])
            take = idx[better]
            points[take] = X[part][better]
            best_cost[take] = cost[part][better]
            used[:, take] = sel[:, None]
    return points, used


def triangulate_robust(rig: Rig, keypoints: FloatArray, world: FloatArray | None = None,
                       settings: RobustSettings | None = None, *,
                       previous: FloatArray | None = None) -> RobustResult:
    """Triangulate MediaPipe landmarks robustly (see the module docstring).

    Parameters
    ----------
    rig : Rig with C >= 2 cameras.
    keypoints : ndarray of shape (C, F, 33, 3)
        Pixel x, pixel y, visibility per camera; NaN where a camera saw no person.
    world : ndarray of shape (C, F, 33, 3), optional
        MediaPipe world landmarks per camera (float64, or float32 as MediaPipe gives them);
        needed to fill joints seen by one camera.
    settings : RobustSettings, optional
    previous : ndarray of shape (33, 3), optional
        Points of the frame before the first one (live use): lets continuity decide which of
        two cameras is swapped when only two disagree.

    Returns
    -------
    RobustResult
        points (F, 33, 3) metres, err_px (F, 33), ncams (F, 33), view_err_px (C, F, 33),
        used (C, F, 33), swapped (C, F), single_view (F, 33), camera_names.

    A long take is triangulated `FRAMES_PER_BLOCK` frames at a time (its working arrays
    cost ~25 kB a frame for two cameras); each block hands the next the labels its last
    frame ended with, so the result is the one of a single pass.
    """
    s = settings or RobustSettings()
    kp, wl = _check_inputs(rig, keypoints, world)
    F, L = kp.shape[1:3]
    if F <= FRAMES_PER_BLOCK:
        return _robust_block(rig, kp, None if wl is None else wl.astype(np.float64, copy=False),
                             s, previous)
    out = _empty_result(rig, F, L)
    carry = previous
    for lo in range(0, F, FRAMES_PER_BLOCK):
        labels = np.full((L, 3), np.nan)
        block = slice(lo, lo + FRAMES_PER_BLOCK)
        part = _robust_block(rig, kp[:, block],
                             None if wl is None else wl[:, block].astype(np.float64), s, carry,
                             labels)
        for name, axis in FRAME_AXIS.items():
            index = (slice(None),) * axis + (block,)
            getattr(out, name)[index] = getattr(part, name)
        carry = labels
    return out


#: The frame axis of each array of a `RobustResult` (its landmark axis, where it has one,
#: comes next).
FRAME_AXIS = {"points": 0, "err_px": 0, "ncams": 0, "view_err_px": 1, "used": 1,
              "swapped": 1, "single_view": 0, "swapped_parts": 2}
#: Those of its arrays that have a landmark axis.
LANDMARK_ARRAYS = ("points", "err_px", "ncams", "view_err_px", "used", "single_view")


def _empty_result(rig: Rig, F: int, L: int) -> RobustResult:
    C, G = len(rig), len(SWAP_GROUPS)
    return RobustResult(points=np.empty((F, L, 3)), err_px=np.empty((F, L)),
                        ncams=np.empty((F, L), dtype=np.int64),
                        view_err_px=np.empty((C, F, L)), used=np.empty((C, F, L), dtype=bool),
                        swapped=np.empty((C, F), dtype=bool),
                        single_view=np.empty((F, L), dtype=bool),
                        camera_names=tuple(rig.names),
                        swapped_parts=np.empty((G, C, F), dtype=bool))


def _robust_block(rig: Rig, kp: FloatArray, wl: FloatArray | None, s: RobustSettings,
                  previous: FloatArray | None, labels_out: FloatArray | None = None
                  ) -> RobustResult:
    """`triangulate_robust` of checked float64 arrays in one pass; ``labels_out`` (33, 3)
    gets the swap labels of the last frame (`detect_swaps`)."""
    C, F, L = kp.shape[:3]
    P = rig.projections()
    und = rig.undistort(kp[..., :2])
    use = usable_views(kp, s.min_visibility)
    weights = np.where(use, kp[..., 2] if s.weighted else 1.0, 0.0)
    swapped = np.zeros((len(SWAP_GROUPS), C, F), dtype=bool)
    if s.fix_swaps:
        swapped = detect_swaps(P, und, weights, truncate_px=s.swap_truncate_px,
                               margin=s.swap_margin, previous=previous, labels_out=labels_out)
        if swapped.any():
            kp, und = apply_swaps(kp, swapped), apply_swaps(und, swapped)
            use, weights = apply_swaps(use, swapped), apply_swaps(weights, swapped)
            wl = None if wl is None else apply_swaps(wl, swapped)
    pts, used = _consensus(P, und, weights, s.max_reprojection_px)
    if s.face_behind_cosine is not None:
        pts, used, use, weights = _drop_faces_from_behind(rig, P, und, pts, used, use,
                                                          weights, s)
    single = np.zeros((F, L), dtype=bool)
    if s.fill_single_view and wl is not None:
        pts, single, source = _fill_single(rig, pts, used, wl, und, use, kp[..., 2], s)
        used = used | (source[None] == np.arange(C)[:, None, None])
    tri = summarise(rig, kp, pts, used)
    err = np.where(single, np.nan, tri.err_px)
    base = {f.name: getattr(tri, f.name) for f in fields(Triangulated)}
    base["err_px"] = err
    return RobustResult(**base, swapped=swapped.any(axis=0), swapped_parts=swapped,
                        single_view=single,
                        camera_names=tuple(rig.names))


def _consensus(P, und, weights, max_px):
    """`consensus_subsets` on (C, F, L) arrays -> points (F, L, 3), used (C, F, L)."""
    C, F, L = weights.shape
    pts, used = consensus_subsets(P, und.reshape(C, F * L, 2), weights.reshape(C, F * L),
                                  max_px)
    return pts.reshape(F, L, 3), used.reshape(C, F, L)


def _drop_faces_from_behind(rig, P, und, pts, used, use, weights, s: RobustSettings):
    """Leave out the face views of cameras behind the person and triangulate those again."""
    behind = facing_cosine(rig, pts) < s.face_behind_cosine  # (C, F); NaN compares False
    face = np.zeros(pts.shape[1], dtype=bool)
    face[[int(j) for j in FACE]] = True
    drop = behind[:, :, None] & face[None, None, :] & use
    if not drop.any():
        return pts, used, use, weights
    use = use & ~drop
    weights = np.where(drop, 0.0, weights)
    frames = np.flatnonzero(drop.any(axis=(0, 2)))
    sub_pts, sub_used = _consensus(P, und[:, frames][:, :, face], weights[:, frames][:, :, face],
                                   s.max_reprojection_px)
    pts, used = pts.copy(), used.copy()
    block, ublock = pts[frames], used[:, frames]
    block[:, face], ublock[:, :, face] = sub_pts, sub_used
    pts[frames], used[:, frames] = block, ublock
    return pts, used, use, weights


def _fill_single(rig, pts, used, wl, und, use, visibility, s: RobustSettings):
    """The most visible usable view of each missing landmark fills it."""
    C = len(rig)
    missing = ~np.isfinite(pts).all(-1)
    vis = np.where(use, np.nan_to_num(visibility), -1.0)
    best = np.argmax(vis, axis=0)
    candidates = (np.arange(C)[:, None, None] == best[None]) & use & missing[None]
    anchors = used.sum(axis=0) >= 2
    return fill_from_world(rig, pts, anchors, wl, und, candidates,
                           min_common=s.single_view_min_common,
                           max_rms_m=s.single_view_max_rms_m)
