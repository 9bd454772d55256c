"""Triangulation of MediaPipe landmark arrays from a calibrated rig.

Views whose landmark visibility is below ``min_visibility`` are left out; the others are
weighted by their visibility in the DLT. Per landmark the mean reprojection error over the
views used and the number of views used are reported. Fewer than two usable views -> NaN.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from iaso.rig import Rig

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Triangulated:
    """Result of triangulating F frames of L landmarks from C cameras.

    points : ndarray of shape (F, L, 3)
        World coordinates (metres); NaN where not triangulated.
    err_px : ndarray of shape (F, L)
        Mean reprojection error over the views used (pixels); NaN where not triangulated.
    ncams : ndarray of shape (F, L), int
        Number of views used (0 where not triangulated).
    view_err_px : ndarray of shape (C, F, L)
        Reprojection error in every view that has the landmark, used or not.
    used : ndarray of shape (C, F, L), bool
        Which views were used.
    """

    points: FloatArray
    err_px: FloatArray
    ncams: npt.NDArray[np.int64]
    view_err_px: FloatArray
    used: npt.NDArray[np.bool_]


def check_keypoints(rig: Rig, keypoints: npt.ArrayLike, n_landmarks: int | None = None
                    ) -> FloatArray:
    """``keypoints`` as float64 (C, F, L, 3) for ``rig``'s C cameras, L = ``n_landmarks``
    when given; `ValueError` saying the expected shape otherwise."""
    kp = np.asarray(keypoints, dtype=np.float64)
    lms = "L" if n_landmarks is None else str(n_landmarks)
    if kp.ndim != 4 or kp.shape[0] != len(rig) or kp.shape[-1] != 3 or (
            n_landmarks is not None and kp.shape[2] != n_landmarks):
        raise ValueError(f"keypoints must have shape (C={len(rig)}, F, {lms}, 3) "
                         f"[x px, y px, visibility], got {kp.shape}")
    return kp


def usable_views(keypoints: FloatArray, min_visibility: float) -> npt.NDArray[np.bool_]:
    """Views with a finite point and visibility >= ``min_visibility``; shape (C, F, L)."""
    kp = np.asarray(keypoints, dtype=np.float64)
    return np.isfinite(kp[..., :2]).all(axis=-1) & (np.nan_to_num(kp[..., 2]) >= min_visibility)


def summarise(rig: Rig, keypoints: FloatArray, points: FloatArray,
              used: npt.NDArray[np.bool_]) -> Triangulated:
    """Reprojection errors and view counts for given 3D points and the views used."""
    view_err = rig.reprojection_error(points, keypoints[..., :2])
    used = used & np.isfinite(points).all(axis=-1)[None]
    ncams = used.sum(axis=0)
    with np.errstate(invalid="ignore"):
        err = np.where(used, view_err, 0.0).sum(axis=0) / ncams
    err = np.where(ncams >= 1, err, np.nan)
    return Triangulated(points, err, ncams.astype(np.int64), view_err, used)


def triangulate_landmarks(
    rig: Rig, keypoints: FloatArray, *, min_visibility: float = 0.5, weighted: bool = True,
) -> Triangulated:
    """Visibility-weighted N-view DLT of landmarks.

    Parameters
    ----------
    rig : Rig with C cameras.
    keypoints : ndarray of shape (C, F, L, 3)
        Pixel x, pixel y, visibility per camera; NaN where a camera saw no person.
    min_visibility : float
        Views below this visibility are left out.
    weighted : bool
        Weight each view's DLT rows by its visibility (False: all used views weigh 1).
    """
    kp = check_keypoints(rig, keypoints)
    use = usable_views(kp, min_visibility)
    weights = np.where(use, kp[..., 2] if weighted else 1.0, 0.0)
    points = rig.triangulate(np.where(use[..., None], kp[..., :2], np.nan), weights)
    return summarise(rig, kp, points, use)
