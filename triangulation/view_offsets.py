"""Systematic per-camera 2D offsets: how far, on average over a take, each camera's
landmarks sit from where the other cameras put them.

A calibration slightly off for one camera, or a pose detector whose landmarks are biased by
the angle it sees the body from, shifts that camera's 2D landmarks by a nearly constant
amount. With three or more cameras the shift shows as a steady residual: the landmarks are
triangulated robustly (`triangulation.robust`), each camera's median residual over the
landmarks seen by at least ``min_views`` views is taken as its offset, the keypoints are
corrected and the loop repeats until the offsets settle (an alternation between structure
and a per-camera 2D bias, the simplest form of a bundle adjustment of the principal points).
A common 3D translation of every point is a gauge of this problem (it shifts all images
together): each round removes from the offsets the image motion of the translation that
best explains them, so the corrected take stays where the uncorrected one was.

With two cameras the part of an offset along the pair's epipolar lines is unobservable:
the pair still agrees with itself (same reprojection error) while the triangulated point
moves in depth. `epipolar_components` splits offsets into that part and the observable
one across the lines, and `pair_shift` gives the 3D displacement they cause.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from iaso.dlt import triangulate
from iaso.errors import UsageError
from iaso.rig import Rig
from iaso.skeleton import N_LANDMARKS, Landmark
from triangulation.landmarks import check_keypoints
from triangulation.robust import RobustSettings, triangulate_robust

FloatArray = npt.NDArray[np.float64]

#: Landmarks the offsets are measured on: shoulders to feet (the face is seen from the
#: front only, so it rarely has three views).
BODY: tuple[Landmark, ...] = tuple(lm for lm in Landmark if lm >= Landmark.LEFT_SHOULDER)


@dataclass(frozen=True)
class ViewOffsets:
    """What `estimate_view_offsets` returns.

    offsets_px : ndarray of shape (C, 2)
        Steady shift (medians over the take, pixels x and y) of each camera's landmarks from
        the consensus;
        subtract it from the keypoints to correct them. NaN for a camera without data.
    n_points : ndarray of shape (C,), int
        Landmark views the last estimate of each camera rests on.
    iterations : int
        Estimation rounds run.
    """

    offsets_px: FloatArray
    n_points: npt.NDArray[np.int64]
    iterations: int

    def corrected(self, keypoints: FloatArray) -> FloatArray:
        """keypoints (C, F, 33, 3) with the offsets removed from x and y (a copy)."""
        kp = np.array(keypoints, dtype=np.float64, copy=True)
        kp[..., :2] -= np.nan_to_num(self.offsets_px)[:, None, None, :]
        return kp


def _residuals(rig: Rig, keypoints: FloatArray, settings: RobustSettings):
    """Residuals (C, F, 33, 2) of every keypoint from the robust points, ncams (F, 33) and
    the points (F, 33, 3)."""
    tri = triangulate_robust(rig, keypoints, None, settings)
    kp = tri.unswapped(keypoints)
    usable = np.nan_to_num(kp[..., 2]) >= settings.min_visibility
    res = kp[..., :2] - rig.project(tri.points)
    return np.where(usable[..., None], res, np.nan), tri.ncams, tri.points


def image_motion(rig: Rig, point: FloatArray, step_m: float = 1e-3) -> FloatArray:
    """Jacobian (C, 2, 3) of every camera's projection at ``point`` (3,): pixels per metre."""
    X = np.asarray(point, dtype=np.float64)
    probes = X + np.concatenate([np.zeros((1, 3)), step_m * np.eye(3)])
    uv = rig.project(probes[None])[:, 0]  # (C, 4, 2)
    return np.transpose(uv[:, 1:] - uv[:, :1], (0, 2, 1)) / step_m


def _median_step(res: FloatArray, keep: npt.NDArray[np.bool_],
                 ) -> tuple[FloatArray, npt.NDArray[np.int64]]:
    """Per-camera median residual (C, 2) over the kept views, and how many there were."""
    step = np.zeros((res.shape[0], 2))
    n = keep.reshape(res.shape[0], -1).sum(axis=1)
    for c in np.flatnonzero(n):
        step[c] = np.median(res[c][keep[c]], axis=0)
    return step, n


def _without_translation(offsets: FloatArray, jac: FloatArray) -> FloatArray:
    """Offsets (C, 2) minus the image motion of the 3D shift that best explains them."""
    A = jac.reshape(-1, 3)
    shift = np.linalg.lstsq(A, offsets.ravel(), rcond=None)[0]
    return offsets - (A @ shift).reshape(offsets.shape)


def estimate_view_offsets(rig: Rig, keypoints: FloatArray, *,
                          landmarks: tuple[Landmark, ...] = BODY, min_views: int = 3,
                          settings: RobustSettings | None = None, max_iter: int = 20,
                          tol_px: float = 0.1) -> ViewOffsets:
    """Per-camera constant 2D offsets that make a multi-camera take consistent.

    Parameters
    ----------
    rig : Rig with C >= 3 cameras.
    keypoints : ndarray of shape (C, F, 33, 3)
        Pixel x, pixel y, visibility; NaN where a camera saw no person.
    landmarks : sequence of Landmark
        Landmarks measured (default: shoulders to feet).
    min_views : int
        Only landmarks triangulated from at least this many views (>= 3) count.
    settings : RobustSettings, optional
        Of the robust triangulation each round (no single-view fills are made).
    max_iter : int
        Most rounds.
    tol_px : float
        Stop once no offset changes by more than this.

    Returns
    -------
    ViewOffsets
    """
    if len(rig) < 3:
        raise ValueError(f"view offsets need at least 3 cameras (with two, the part along "
                         f"the epipolar lines cannot be observed); the rig has {len(rig)}")
    kp = check_keypoints(rig, keypoints, N_LANDMARKS)
    if min_views < 3 or min_views > len(rig):
        raise UsageError(f"min_views must be between 3 and the {len(rig)} cameras, "
                         f"got {min_views}")
    if max_iter < 1 or not tol_px > 0:
        raise UsageError(f"max_iter must be >= 1 and tol_px > 0, got {max_iter}, {tol_px}")
    s = settings or RobustSettings()
    cols = np.zeros(N_LANDMARKS, dtype=bool)
    cols[[int(lm) for lm in landmarks]] = True
    offsets = np.zeros((len(rig), 2))
    n = np.zeros(len(rig), dtype=np.int64)
    rounds = 0
    while rounds < max_iter:
        rounds += 1
        corr = kp.copy()
        corr[..., :2] -= offsets[:, None, None, :]
        res, ncams, points = _residuals(rig, corr, s)
        keep = ((ncams >= min_views) & cols[None])[None] & np.isfinite(res).all(-1)
        step, n = _median_step(res, keep)
        if not n.any():
            break
        centre = np.median(points[keep.any(axis=0)], axis=0)
        new = _without_translation(offsets + step, image_motion(rig, centre))
        change = np.abs(new - offsets).max()
        offsets = new
        if change <= tol_px:
            break
    offsets[n == 0] = np.nan
    return ViewOffsets(offsets, n, rounds)


def epipolar_components(rig: Rig, offsets_px: FloatArray, point: FloatArray,
                        pair: tuple[int, int] = (0, 1)) -> FloatArray:
    """Split two cameras' offsets into the parts along and across their epipolar lines.

    Along the line through the image of ``point``, an offset only moves the pair's
    triangulated point in depth, which the pair cannot notice; across it, the offset shows
    as reprojection error.

    Parameters
    ----------
    rig : Rig
    offsets_px : ndarray of shape (C, 2)
        Per-camera offsets (e.g. `ViewOffsets.offsets_px`).
    point : ndarray of shape (3,)
        Where the lines are taken (e.g. the body's centre), world metres.
    pair : (int, int)
        The two cameras.

    Returns
    -------
    ndarray of shape (2, 2): per camera of the pair, (along, across) in pixels; along is
    signed (direction of increasing depth from the other camera), across is >= 0.
    """
    o = np.asarray(offsets_px, dtype=np.float64)
    X = np.asarray(point, dtype=np.float64)
    if o.shape != (len(rig), 2) or X.shape != (3,):
        raise ValueError(f"expected offsets_px ({len(rig)}, 2) and point (3,), got {o.shape}, "
                         f"{X.shape}")
    if len(set(pair)) != 2 or not all(0 <= c < len(rig) for c in pair):
        raise ValueError(f"pair must name two different cameras of the {len(rig)}, got {pair}")
    out = np.empty((2, 2))
    for k, (c, other) in enumerate((pair, pair[::-1])):
        ray = X - rig.cameras[other].position
        ray /= np.linalg.norm(ray)
        ends = rig.project(np.stack([X - 0.05 * ray, X + 0.05 * ray])[None])[c, 0]
        direction = (ends[1] - ends[0]) / np.linalg.norm(ends[1] - ends[0])
        along = float(o[c] @ direction)
        out[k] = along, float(np.sqrt(max(o[c] @ o[c] - along ** 2, 0.0)))
    return out


def pair_shift(rig: Rig, offsets_px: FloatArray, point: FloatArray,
               pair: tuple[int, int] = (0, 1)) -> tuple[FloatArray, float]:
    """Where two cameras alone put ``point`` when their views carry ``offsets_px``.

    Parameters
    ----------
    rig : Rig
    offsets_px : ndarray of shape (C, 2)
    point : ndarray of shape (3,), world metres
    pair : (int, int)

    Returns
    -------
    shift : ndarray of shape (3,)
        The pair's DLT point minus ``point`` (metres).
    error_px : float
        Mean reprojection error of that point in the pair's offset views: all the pair
        can notice of the offsets.
    """
    o = np.asarray(offsets_px, dtype=np.float64)
    X = np.asarray(point, dtype=np.float64)
    if o.shape != (len(rig), 2) or X.shape != (3,):
        raise ValueError(f"expected offsets_px ({len(rig)}, 2) and point (3,), got {o.shape}, "
                         f"{X.shape}")
    sub = rig.subset(list(pair))
    seen = sub.project(X[None, None])[:, 0, 0] + o[list(pair)]  # (2, 2) distorted pixels
    und = sub.undistort(seen[:, None, None])[:, 0, 0]
    moved = triangulate(sub.projections(), und, np.ones(2))
    err = np.linalg.norm(sub.project(moved[None, None])[:, 0, 0] - seen, axis=-1)
    return moved - X, float(err.mean())
