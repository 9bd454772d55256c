"""Left/right swaps: find cameras whose left and right landmarks are exchanged in a frame.

MediaPipe sometimes labels a person's left limbs as right in one view (side-on or
back-facing poses), often for the arms or legs only. Such a view is geometrically
inconsistent with the others, so the assignment that reprojects best tells which cameras are
swapped. Each body part of `SWAP_GROUPS` (torso with face, arms, legs) is decided on its own:

1. For every swap pattern (which cameras are mirrored) the lateral landmarks are
   triangulated from all usable views and scored by the sum of their reprojection errors,
   each truncated at ``truncate_px`` so that a single outlier view cannot dominate.
   A pattern and its complement describe the same geometry (only the body's labels differ),
   so only the ``2**(C-1)`` patterns that leave the last camera unswapped are scored.
2. A pattern is accepted when its score beats the unswapped one by the relative ``margin``.
3. Between a pattern and its complement the one mirroring fewer cameras wins (the majority of
   views is trusted). On a tie (e.g. two cameras, one of them swapped) the torso's
   chirality decides when it is clear (the face must point to the body's front,
   ``(left_hip - right_hip) x (mid_shoulder - mid_hip)``), else continuity: the labelling
   closer to the previous frame's corrected points (``previous`` for the first frame, live).
   Undecidable ties are left uncorrected.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from iaso.dlt import triangulate
from iaso.skeleton import MIRROR_PERMUTATION, Landmark

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

_PERM = np.asarray(MIRROR_PERMUTATION)
#: Chirality (metres, summed over the two face cues) trusted over continuity.
CONFIDENT_CHIRALITY_M = 0.1

def _landmarks(first: Landmark, last: Landmark, *extra: Landmark) -> npt.NDArray[np.int64]:
    return np.array(sorted([*range(int(first), int(last) + 1), *map(int, extra)]))


#: Body parts MediaPipe swaps independently (each closed under mirroring, sorted).
SWAP_GROUPS: dict[str, npt.NDArray[np.int64]] = {
    "torso": _landmarks(Landmark.NOSE, Landmark.RIGHT_SHOULDER, Landmark.LEFT_HIP,
                        Landmark.RIGHT_HIP),
    "arms": _landmarks(Landmark.LEFT_ELBOW, Landmark.RIGHT_THUMB),
    "legs": _landmarks(Landmark.LEFT_KNEE, Landmark.RIGHT_FOOT_INDEX),
}


def pinhole_errors(projections: FloatArray, points_3d: FloatArray,
                   points_2d: FloatArray) -> FloatArray:
    """Reprojection error through the pinhole matrices (undistorted pixel space).

    Parameters
    ----------
    projections : ndarray of shape (C, 3, 4)
    points_3d : ndarray of shape (..., 3)
    points_2d : ndarray of shape (C, ..., 2), undistorted pixels

    Returns
    -------
    ndarray of shape (C, ...); NaN where either point is missing.
    """
    P = np.asarray(projections, dtype=np.float64)
    X = np.asarray(points_3d, dtype=np.float64)
    h = np.einsum("cij,...j->c...i", P[:, :, :3], X) + P[:, :, 3].reshape(
        (P.shape[0],) + (1,) * (X.ndim - 1) + (3,))
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = h[..., :2] / h[..., 2:3]
    return np.linalg.norm(uv - points_2d, axis=-1)


def _group_permutation(landmarks: npt.ArrayLike | None) -> npt.NDArray[np.int64]:
    if landmarks is None:
        return _PERM
    perm = np.arange(len(_PERM))
    idx = np.asarray(landmarks, dtype=np.int64)
    perm[idx] = _PERM[idx]
    return perm


def mirror_views(array: npt.NDArray, swapped: BoolArray,
                 landmarks: npt.ArrayLike | None = None) -> npt.NDArray:
    """Exchange left and right landmarks in the (camera, frame) pairs marked ``swapped``.

    Parameters
    ----------
    array : ndarray of shape (C, F, 33, ...)
    swapped : ndarray of shape (C, F), bool
    landmarks : sequence of int, optional
        Mirror only these landmarks (a set closed under mirroring, e.g. a `SWAP_GROUPS`
        value); default all.

    Returns
    -------
    ndarray of the same shape (a copy).
    """
    a = np.asarray(array)
    sw = np.asarray(swapped, dtype=bool)
    if sw.shape != a.shape[:2] or a.shape[2] != len(_PERM):
        raise ValueError(f"array must have shape (C, F, 33, ...) with (C, F) = {sw.shape}, "
                         f"got {a.shape}")
    mask = sw.reshape(sw.shape + (1,) * (a.ndim - 2))
    return np.where(mask, a[:, :, _group_permutation(landmarks)], a)


def apply_swaps(array: npt.NDArray, swapped: BoolArray) -> npt.NDArray:
    """Undo the swaps found by `detect_swaps`: array (C, F, 33, ...), swapped (G, C, F)."""
    out = np.asarray(array)
    for group, sw in zip(SWAP_GROUPS.values(), swapped, strict=True):
        if sw.any():
            out = mirror_views(out, sw, group)
    return out


def _patterns(n_cameras: int) -> BoolArray:
    """Swap patterns with the last camera unswapped, shape (2**(C-1), C); row 0 swaps none."""
    codes = np.arange(2 ** (n_cameras - 1))
    return ((codes[:, None] >> np.arange(n_cameras)) & 1).astype(bool)


def chirality(points: FloatArray) -> FloatArray:
    """Positive where the face points to the body's front, negative when mirrored.

    Parameters
    ----------
    points : ndarray of shape (F, 33, 3)

    Returns
    -------
    ndarray of shape (F,), metres; NaN where the hips, shoulders or face are missing.
    """
    L = Landmark
    p = np.asarray(points, dtype=np.float64)
    mid_hip = (p[:, L.LEFT_HIP] + p[:, L.RIGHT_HIP]) / 2
    mid_shoulder = (p[:, L.LEFT_SHOULDER] + p[:, L.RIGHT_SHOULDER]) / 2
    forward = np.cross(p[:, L.LEFT_HIP] - p[:, L.RIGHT_HIP], mid_shoulder - mid_hip)
    with np.errstate(invalid="ignore"):
        forward /= np.linalg.norm(forward, axis=-1, keepdims=True)
    cues = np.stack([
        p[:, L.NOSE] - mid_shoulder,
        p[:, L.NOSE] - (p[:, L.LEFT_EAR] + p[:, L.RIGHT_EAR]) / 2,
    ])
    dots = np.einsum("kfi,fi->kf", cues, forward)
    with np.errstate(invalid="ignore"):
        total = np.nansum(dots, axis=0)
    return np.where(np.isfinite(dots).any(axis=0), total, np.nan)


def detect_swaps(projections: FloatArray, points_2d: FloatArray, weights: FloatArray, *,
                 truncate_px: float = 30.0, margin: float = 0.25,
                 previous: FloatArray | None = None,
                 labels_out: FloatArray | None = None) -> BoolArray:
    """Which cameras have left and right exchanged, per body part and frame.

    Parameters
    ----------
    projections : ndarray of shape (C, 3, 4)
    points_2d : ndarray of shape (C, F, 33, 2)
        Undistorted pixels; NaN where unseen.
    weights : ndarray of shape (C, F, 33)
        DLT weight of each view; 0 for views not to use.
    truncate_px : float
        Cap on one view's reprojection error in the cost.
    margin : float
        Relative cost reduction a swap must bring (0.25: 25 % lower than unswapped).
    previous : ndarray of shape (33, 3), optional
        The corrected points of the frame before the first one (live use), for continuity.
    labels_out : ndarray of shape (33, 3), optional
        Filled with the last frame's points under the labels it ends with: passed as
        ``previous`` of the next block of frames, blocks decide as one call over all would.

    Returns
    -------
    swapped : ndarray of shape (G, C, F), bool
        Per `SWAP_GROUPS` entry (in order), camera and frame.
    """
    P = np.asarray(projections, dtype=np.float64)
    x = np.asarray(points_2d, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    C, F = x.shape[:2]
    if x.shape[2:] != (len(_PERM), 2) or w.shape != x.shape[:3] or P.shape != (C, 3, 4):
        raise ValueError(f"expected projections (C,3,4), points_2d (C,F,33,2), weights "
                         f"(C,F,33); got {P.shape}, {x.shape}, {w.shape}")
    out = np.zeros((len(SWAP_GROUPS), C, F), dtype=bool)
    if C < 2 or F == 0:
        if labels_out is not None:
            labels_out[...] = np.nan if previous is None else previous
        return out
    patterns = _patterns(C)
    cost, points = _pattern_costs(P, x, w, patterns, truncate_px)
    for g, (name, group) in enumerate(SWAP_GROUPS.items()):
        torso = name == "torso"
        lateral = group[_PERM[group] != group]
        out[g], last = _decide_group(patterns, cost[:, :, lateral].sum(axis=2),
                                     points[:, :, group], group, margin, previous,
                                     use_chirality=torso, hint=None if torso else out[0])
        if labels_out is not None:
            labels_out[group] = last
    return out


def _pattern_costs(P, x, w, patterns, truncate_px, frames_per_call: int = 1000):
    """Truncated reprojection cost (K, F, 33) and points (K, F, 33, 3) under each pattern.

    Groups are closed under mirroring, so one whole-body triangulation per pattern scores
    every group at once; all patterns go into one DLT call per block of frames.
    """
    K = patterns.shape[0]
    F = x.shape[1]
    cost = np.empty((K, F, len(_PERM)))
    points = np.empty((K, F, len(_PERM), 3))
    m = patterns.T[:, :, None, None]  # (C, K, 1, 1)
    for lo in range(0, F, frames_per_call):
        xb, wb = x[:, lo:lo + frames_per_call], w[:, lo:lo + frames_per_call]
        xs = np.where(m[..., None], xb[:, None][:, :, :, _PERM], xb[:, None])  # (C,K,f,33,2)
        ws = np.where(m, wb[:, None][:, :, :, _PERM], wb[:, None])
        X = triangulate(P, xs, ws)
        err = pinhole_errors(P, X, xs)
        points[:, lo:lo + frames_per_call] = X
        cost[:, lo:lo + frames_per_call] = np.where(
            ws > 0, np.minimum(np.nan_to_num(err, nan=truncate_px), truncate_px), 0.0).sum(0)
    return cost, points


def _decide_group(patterns, costs, points, group, margin, previous, use_chirality, hint):
    """Swap decision for one group from its costs (K, F) and points (K, F, G, 3) per
    pattern: swapped (C, F) bool and the last frame's points (G, 3) under the labels it
    ends with."""
    F = costs.shape[1]
    C = patterns.shape[1]
    gperm = np.searchsorted(group, _PERM[group])  # mirroring inside the group's columns
    best = np.argmin(costs, axis=0)
    frames = np.arange(F)
    accept = (best > 0) & (costs[best, frames] < (1.0 - margin) * costs[0])
    chosen = patterns[best]  # (F, C)
    n = chosen.sum(axis=1)
    labelled = points[best, frames]  # (F, G, 3) with the labels of `chosen`
    complement = C - n < n
    tie = accept & (C - n == n)
    # the labels each frame ends with, for continuity: unswapped where not accepted
    final = np.where(accept[:, None, None],
                     np.where(complement[:, None, None], labelled[:, gperm], labelled),
                     points[0])
    chir = np.full(F, np.nan)
    if use_chirality and tie.any():
        full = np.full((F, len(_PERM), 3), np.nan)
        full[:, group] = labelled
        chir = chirality(full)
    ref = None if previous is None else np.asarray(previous, dtype=np.float64)[group]
    # a limb tie follows the torso when the torso was swapped in one of the two ways
    follow = np.zeros(F)
    if hint is not None:
        follow = (np.where((chosen == hint.T).all(axis=1), -1.0, 0.0)
                  + np.where((~chosen == hint.T).all(axis=1), 1.0, 0.0))
    flip, decided = _break_ties(labelled, final, gperm, np.flatnonzero(tie), chir, follow, ref)
    complement[tie] = flip
    accept[np.flatnonzero(tie)[~decided]] = False
    chosen = np.where(complement[:, None], ~chosen, chosen)
    swapped = np.zeros((C, F), dtype=bool)
    swapped[:, accept] = chosen[accept].T
    return swapped, final[-1]


def _break_ties(labelled: FloatArray, final: FloatArray, gperm, ties: npt.NDArray[np.int64],
                chir: FloatArray, follow: FloatArray, previous: FloatArray | None,
                ) -> tuple[BoolArray, BoolArray]:
    """Resolve frames whose pattern and complement mirror equally many cameras.

    A confident chirality decides (torso), else the torso's decision (limbs: ``follow`` +1
    take the complement, -1 keep, 0 no hint), else continuity (the labelling closer to the
    previous frame's points), else any chirality. ``labelled`` (F, G, 3) holds each frame's points
    under its chosen pattern, ``final`` (F, G, 3) the labels frames end with (updated in
    place). Returns (flip, decided), both of shape (len(ties),): flip = take the complement.
    """
    flip = np.zeros(len(ties), dtype=bool)
    decided = np.zeros(len(ties), dtype=bool)
    for k, f in enumerate(ties):
        if abs(chir[f]) >= CONFIDENT_CHIRALITY_M:
            flip[k], decided[k] = chir[f] < 0, True
        elif follow[f] != 0:
            flip[k], decided[k] = follow[f] > 0, True
        ref = previous if f == 0 else final[f - 1]
        if not decided[k] and ref is not None:
            d_same = np.linalg.norm(labelled[f] - ref, axis=-1)
            d_flip = np.linalg.norm(labelled[f, gperm] - ref, axis=-1)
            ok = np.isfinite(d_same) & np.isfinite(d_flip)
            if ok.any() and d_same[ok].sum() != d_flip[ok].sum():
                flip[k], decided[k] = d_flip[ok].sum() < d_same[ok].sum(), True
        if not decided[k] and np.isfinite(chir[f]):
            flip[k], decided[k] = chir[f] < 0, True
        final[f] = labelled[f, gperm] if flip[k] else labelled[f]
    return flip, decided
