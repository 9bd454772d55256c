"""Joints seen by one camera, filled from that camera's MediaPipe world landmarks.

MediaPipe's world landmarks are a metric 3D skeleton per camera (origin between the hips,
camera-oriented axes). Fitted to the triangulated joints of the same frame by a similarity
transform (Umeyama 1991, "Least-squares estimation of transformation parameters between two
point patterns"), they place the joints the other cameras missed. The filled point is then
moved along the camera's viewing ray through the observed pixel, keeping the fitted depth,
so that it agrees exactly with the one 2D observation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from iaso.rig import Rig

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True)
class Similarity:
    """Per-frame similarity transforms ``dst = scale * R @ src + t``.

    scale : ndarray of shape (F,)
    rotation : ndarray of shape (F, 3, 3)
    translation : ndarray of shape (F, 3)
    rms_m : ndarray of shape (F,)
        Root-mean-square residual over the points fitted; NaN where not fitted.
    n_points : ndarray of shape (F,), int
        Number of point pairs used.
    """

    scale: FloatArray
    rotation: FloatArray
    translation: FloatArray
    rms_m: FloatArray
    n_points: npt.NDArray[np.int64]

    def apply(self, points: FloatArray) -> FloatArray:
        """points : ndarray of shape (F, N, 3) -> transformed, same shape."""
        return (self.scale[:, None, None] * np.einsum("fij,fnj->fni", self.rotation, points)
                + self.translation[:, None, :])


def fit_similarity(src: FloatArray, dst: FloatArray, mask: BoolArray,
                   min_points: int = 3) -> Similarity:
    """Umeyama least-squares similarity from ``src`` to ``dst``, batched over frames.

    Parameters
    ----------
    src, dst : ndarray of shape (F, N, 3)
    mask : ndarray of shape (F, N), bool
        Point pairs to fit (both must be finite there).
    min_points : int
        Frames with fewer pairs get NaN transforms.
    """
    src = np.asarray(src, dtype=np.float64)
    dst = np.asarray(dst, dtype=np.float64)
    m = (np.asarray(mask, dtype=bool) & np.isfinite(src).all(-1)
         & np.isfinite(dst).all(-1))
    if src.shape != dst.shape or src.ndim != 3 or src.shape[-1] != 3 or m.shape != src.shape[:2]:
        raise ValueError(f"src, dst must have shape (F, N, 3) and mask (F, N); got "
                         f"{src.shape}, {dst.shape}, {np.shape(mask)}")
    n = m.sum(axis=1)
    wgt = m / np.maximum(n, 1)[:, None]
    s0 = np.where(m[..., None], src, 0.0)
    d0 = np.where(m[..., None], dst, 0.0)
    mu_s = np.einsum("fn,fni->fi", wgt, s0)
    mu_d = np.einsum("fn,fni->fi", wgt, d0)
    sc = np.where(m[..., None], s0 - mu_s[:, None], 0.0)
    dc = np.where(m[..., None], d0 - mu_d[:, None], 0.0)
    cov = np.einsum("fn,fni,fnj->fij", wgt, dc, sc)
    U, D, Vt = np.linalg.svd(cov)
    sign = np.sign(np.linalg.det(U) * np.linalg.det(Vt))
    sign = np.where(sign == 0, 1.0, sign)
    S = np.ones((len(n), 3))
    S[:, 2] = sign
    R = np.einsum("fij,fj,fjk->fik", U, S, Vt)
    var_s = np.einsum("fn,fni,fni->f", wgt, sc, sc)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = (D * S).sum(axis=1) / var_s
    t = mu_d - scale[:, None] * np.einsum("fij,fj->fi", R, mu_s)
    bad = (n < min_points) | ~(var_s > 0)
    scale[bad] = np.nan
    R[bad] = np.nan
    t[bad] = np.nan
    fit = Similarity(scale, R, t, np.full(len(n), np.nan), n.astype(np.int64))
    res = np.linalg.norm(fit.apply(src) - dst, axis=-1)
    with np.errstate(invalid="ignore"):
        rms = np.sqrt(np.where(m, res**2, 0.0).sum(axis=1) / n)
    rms[bad] = np.nan
    return Similarity(scale, R, t, rms, n.astype(np.int64))


def snap_to_ray(rig: Rig, camera: int, points: FloatArray, pixels_undistorted: FloatArray,
                ) -> FloatArray:
    """Move points onto the camera ray through their pixel, keeping their depth.

    points : ndarray of shape (..., 3); pixels_undistorted : ndarray of shape (..., 2).
    Returns ndarray of shape (..., 3).
    """
    cam = rig.cameras[camera]
    depth = cam.depth(points)
    uv1 = np.concatenate([pixels_undistorted, np.ones((*pixels_undistorted.shape[:-1], 1))],
                         axis=-1)
    ray_cam = uv1 @ np.linalg.inv(cam.matrix).T  # z component 1
    ray_world = ray_cam @ cam.rotation_matrix  # R^T applied to row vectors
    return cam.position + depth[..., None] * ray_world


def fill_from_world(rig: Rig, points: FloatArray, anchors: BoolArray, world: FloatArray,
                    pixels_undistorted: FloatArray, candidates: BoolArray, *,
                    min_common: int = 6, max_rms_m: float = 0.05,
                    snap: bool = True) -> tuple[FloatArray, BoolArray, npt.NDArray[np.int64]]:
    """Fill joints seen by one camera from that camera's world landmarks.

    Parameters
    ----------
    rig : Rig with C cameras.
    points : ndarray of shape (F, L, 3)
        Triangulated points (NaN where missing).
    anchors : ndarray of shape (F, L), bool
        Points trusted for the fit (triangulated from >= 2 views).
    world : ndarray of shape (C, F, L, 3)
        MediaPipe world landmarks per camera (metres, camera-oriented axes).
    pixels_undistorted : ndarray of shape (C, F, L, 2)
    candidates : ndarray of shape (C, F, L), bool
        Views allowed to fill a missing point; where several cameras are candidates for the
        same point the earliest in camera order wins (callers order them by preference).
    min_common : int
        Fewest anchors shared with the world landmarks for a frame to be fitted.
    max_rms_m : float
        Fits with a larger residual are not used.
    snap : bool
        Move the filled point onto the camera ray through the observed pixel.

    Returns
    -------
    points : ndarray of shape (F, L, 3), with the filled points
    filled : ndarray of shape (F, L), bool
    source : ndarray of shape (F, L), int; the camera each filled point came from, -1 elsewhere
    """
    out = np.array(points, dtype=np.float64, copy=True)
    filled = np.zeros(out.shape[:2], dtype=bool)
    source = np.full(out.shape[:2], -1, dtype=np.int64)
    for c in range(len(rig)):
        want = candidates[c] & ~filled & ~np.isfinite(out).all(-1)
        frames = np.flatnonzero(want.any(axis=1))
        if frames.size == 0:
            continue
        fit = fit_similarity(world[c, frames], points[frames], anchors[frames], min_common)
        good = np.isfinite(fit.rms_m) & (fit.rms_m <= max_rms_m)
        frames, w = frames[good], want[frames[good]]
        if frames.size == 0:
            continue
        sub = Similarity(fit.scale[good], fit.rotation[good], fit.translation[good],
                         fit.rms_m[good], fit.n_points[good])
        placed = sub.apply(world[c, frames])
        if snap:
            placed = snap_to_ray(rig, c, placed, pixels_undistorted[c, frames])
        w &= np.isfinite(placed).all(-1)
        block = out[frames]
        block[w] = placed[w]
        out[frames] = block
        filled[frames] |= w
        src_block = source[frames]
        src_block[w] = c
        source[frames] = src_block
    return out, filled, source
