"""Offline spatio-temporal refinement of a triangulated take (Anipose's idea).

After the robust per-frame triangulation, all 3D landmarks of a window of frames are
adjusted together by robust non-linear least squares (soft-L1 loss, sparse analytic
Jacobian, Levenberg-Marquardt with sparse direct steps), every term scaled to pixels so
that one loss scale fits all:

(a) reprojection: the views each landmark was triangulated from (``used``), pinhole
    projection of undistorted pixels, weighted by ``sqrt(visibility)``;
(b) temporal smoothness: second differences of each landmark's trajectory, ``accel_m``
    metres per frame^2 counting as one pixel;
(c) soft limb lengths: thigh, shank, upper arm, forearm (and the hip and shoulder widths)
    pulled to per-window lengths that are unknowns themselves (initialised by the median),
    ``bone_m`` metres counting as one pixel; left and right lengths tied softly
    (``symmetry_m`` per pixel);
(d) landmarks seen by fewer than two views (single-view fills, interpolated samples) held
    to their initial position, ``prior_m`` metres per pixel: one ray and second
    differences alone would let them drift along the ray at constant speed.

Landmarks missing in the input stay missing (they are not variables). Long takes are
solved in overlapping windows (``window_s``), so the cost grows linearly with the take;
each window keeps its centre part.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.sparse import coo_matrix

from iaso.errors import UsageError, require_positive
from iaso.least_squares import minimise_soft_l1
from iaso.skeleton import Landmark
from triangulation.bones import LIMB_BONES

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

_L = Landmark
#: Bones held to a per-take length: the limb bones plus the hip and shoulder widths.
REFINE_BONES: tuple[tuple[Landmark, Landmark], ...] = (
    *LIMB_BONES, (_L.LEFT_HIP, _L.RIGHT_HIP), (_L.LEFT_SHOULDER, _L.RIGHT_SHOULDER))


def _symmetric_pairs(bones) -> list[tuple[int, int]]:
    """Index pairs (left bone, right bone) of `bones` that mirror each other."""
    names = [(a.name, b.name) for a, b in bones]
    pairs = []
    for i, (a, b) in enumerate(names):
        if a.startswith("LEFT_") and b.startswith("LEFT_"):
            twin = (a.replace("LEFT_", "RIGHT_"), b.replace("LEFT_", "RIGHT_"))
            if twin in names:
                pairs.append((i, names.index(twin)))
    return pairs


@dataclass(frozen=True)
class RefineSettings:
    """Typed settings of `refine_points`.

    scale_px : loss scale (pixels) of the robust ``soft_l1`` loss.
    accel_m : second difference (metres per frame^2) weighted like one pixel.
    bone_m : bone length deviation (metres) weighted like one pixel.
    symmetry_m : left/right length difference (metres) weighted like one pixel.
    prior_m : distance (metres) from the initial position, weighted like one pixel, of
        landmarks seen by fewer than two views.
    window_s : frames solved together (seconds); longer takes are split.
    overlap_s : frames on each side of a window's kept part, solved but not kept.
    max_iter : iteration cap of each window's solve.
    """

    scale_px: float = 3.0
    accel_m: float = 0.002
    bone_m: float = 0.002
    symmetry_m: float = 0.02
    prior_m: float = 0.01
    window_s: float = 2.0
    overlap_s: float = 0.25
    max_iter: int = 20

    def __post_init__(self) -> None:
        require_positive(self, ("scale_px", "accel_m", "bone_m", "symmetry_m", "prior_m",
                                "window_s"), prefix="refine ")
        if not self.overlap_s >= 0:
            raise UsageError(f"refine overlap_s must be >= 0, got {self.overlap_s}")
        if self.max_iter < 1:
            raise UsageError(f"refine max_iter must be at least 1, got {self.max_iter}")


@dataclass(frozen=True)
class _Problem:
    """Index structure of one window: which variables every residual touches."""

    var: npt.NDArray[np.int64]  # (F, L) variable of each landmark, -1 where missing
    obs_cam: npt.NDArray[np.int64]  # (n_obs,)
    obs_var: npt.NDArray[np.int64]
    obs_xy: FloatArray  # (n_obs, 2)
    obs_w: FloatArray  # (n_obs,) sqrt(weight) / 1 px
    acc: npt.NDArray[np.int64]  # (n_acc, 3) variables at f-1, f, f+1
    bone_ab: npt.NDArray[np.int64]  # (n_bone, 2)
    bone_k: npt.NDArray[np.int64]  # (n_bone,) which bone
    pairs: npt.NDArray[np.int64]  # (n_pair, 2) symmetric bones
    weak: npt.NDArray[np.int64]  # variables seen by < 2 views
    weak_x0: FloatArray  # (n_weak, 3) their initial positions
    n_points: int
    n_bones: int


def _build(points: FloatArray, used: BoolArray, points_2d: FloatArray, weights: FloatArray,
           bones, sym: bool) -> _Problem:
    F, L = points.shape[:2]
    have = np.isfinite(points).all(-1)
    var = np.full((F, L), -1, dtype=np.int64)
    var[have] = np.arange(int(have.sum()))
    obs = used & have[None] & np.isfinite(points_2d).all(-1) & (weights > 0)
    cam, fr, lm = np.nonzero(obs)
    trip = have[:-2] & have[1:-1] & have[2:]
    tf, tl = np.nonzero(trip)
    acc = np.stack([var[tf, tl], var[tf + 1, tl], var[tf + 2, tl]], axis=1)
    a = np.array([int(x) for x, _ in bones])
    b = np.array([int(y) for _, y in bones])
    both = have[:, a] & have[:, b]
    bf, bk = np.nonzero(both)
    pairs = np.array(_symmetric_pairs(bones) if sym else [], dtype=np.int64).reshape(-1, 2)
    weak = have & (obs.sum(axis=0) < 2)
    return _Problem(var, cam, var[fr, lm], points_2d[cam, fr, lm],
                    np.sqrt(weights[cam, fr, lm]), acc,
                    np.stack([var[bf, a[bk]], var[bf, b[bk]]], axis=1), bk, pairs,
                    var[weak], points[weak], int(have.sum()), len(bones))


def _reprojection_terms(X, pr: _Problem, P):
    """(a): residuals (2 n_obs,) and Jacobian triplets (rows, cols, values)."""
    Pc = P[pr.obs_cam]  # (n, 3, 4)
    h = np.einsum("nij,nj->ni", Pc[:, :, :3], X[pr.obs_var]) + Pc[:, :, 3]
    uv = h[:, :2] / h[:, 2:3]
    r = (pr.obs_w[:, None] * (uv - pr.obs_xy)).ravel()
    # d(uv)/dX = (P_r - uv_r P_2) / h_2, rows 0 and 1
    d = (Pc[:, :2, :3] - uv[:, :, None] * Pc[:, 2:3, :3]) / h[:, 2, None, None]
    d *= pr.obs_w[:, None, None]
    n = len(pr.obs_var)
    cols = (3 * pr.obs_var[:, None, None] + np.arange(3)[None, None]).repeat(2, 1).ravel()
    return r, [np.repeat(np.arange(2 * n), 3)], [cols], [d.ravel()]


def _smoothness_terms(X, pr: _Problem, s: RefineSettings):
    """(b): second differences over metres per frame^2 per pixel."""
    r = ((X[pr.acc[:, 0]] - 2 * X[pr.acc[:, 1]] + X[pr.acc[:, 2]]) / s.accel_m).ravel()
    idx = np.arange(r.size)
    rows, cols, vals = [], [], []
    for t, coef in enumerate((1.0, -2.0, 1.0)):
        rows.append(idx)
        cols.append((3 * pr.acc[:, t, None] + np.arange(3)).ravel())
        vals.append(np.full(r.size, coef / s.accel_m))
    return r, rows, cols, vals


def _bone_terms(X, lengths, pr: _Problem, s: RefineSettings):
    """(c): bone length minus its unknown length, then left minus right lengths."""
    d = X[pr.bone_ab[:, 0]] - X[pr.bone_ab[:, 1]]
    norm = np.linalg.norm(d, axis=-1)
    r_bone = (norm - lengths[pr.bone_k]) / s.bone_m
    unit = d / np.maximum(norm, 1e-9)[:, None] / s.bone_m
    idx = np.arange(r_bone.size)
    rows = [np.repeat(idx, 3), np.repeat(idx, 3), idx]
    cols = [(3 * pr.bone_ab[:, 0, None] + np.arange(3)).ravel(),
            (3 * pr.bone_ab[:, 1, None] + np.arange(3)).ravel(), 3 * pr.n_points + pr.bone_k]
    vals = [unit.ravel(), -unit.ravel(), np.full(r_bone.size, -1.0 / s.bone_m)]
    r_sym = (lengths[pr.pairs[:, 0]] - lengths[pr.pairs[:, 1]]) / s.symmetry_m
    sym = r_bone.size + np.arange(r_sym.size)
    rows += [sym, sym]
    cols += [3 * pr.n_points + pr.pairs[:, 0], 3 * pr.n_points + pr.pairs[:, 1]]
    vals += [np.full(r_sym.size, 1.0 / s.symmetry_m), np.full(r_sym.size, -1.0 / s.symmetry_m)]
    return np.concatenate([r_bone, r_sym]), rows, cols, vals


def _prior_terms(X, pr: _Problem, s: RefineSettings):
    """(d): weakly seen landmarks from their start, metres per pixel."""
    r = ((X[pr.weak] - pr.weak_x0) / s.prior_m).ravel()
    return (r, [np.arange(r.size)], [(3 * pr.weak[:, None] + np.arange(3)).ravel()],
            [np.full(r.size, 1.0 / s.prior_m)])


def _residuals(z: FloatArray, pr: _Problem, P: FloatArray, s: RefineSettings):
    """Residual vector and sparse Jacobian (pixel units) at the parameters ``z``."""
    X = z[:3 * pr.n_points].reshape(-1, 3)
    lengths = z[3 * pr.n_points:]
    parts = [_reprojection_terms(X, pr, P), _smoothness_terms(X, pr, s),
             _bone_terms(X, lengths, pr, s), _prior_terms(X, pr, s)]
    rows, cols, vals = [], [], []
    base = 0
    for r, rr, cc, vv in parts:
        rows += [base + x for x in rr]
        cols += cc
        vals += vv
        base += r.size
    r = np.concatenate([p[0] for p in parts])
    J = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                   shape=(r.size, z.size)).tocsr()
    return r, J


def _solve_window(P, points, used, points_2d, weights, s: RefineSettings, bones, sym):
    pr = _build(points, used, points_2d, weights, bones, sym)
    if pr.n_points == 0:
        return points
    X0 = points[np.isfinite(points).all(-1)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        a = [int(x) for x, _ in bones]
        b = [int(y) for _, y in bones]
        med = np.nanmedian(np.linalg.norm(points[:, a] - points[:, b], axis=-1), axis=0)
    med = np.where(np.isfinite(med), med, 0.3)
    z = minimise_soft_l1(lambda z: _residuals(z, pr, P, s), np.concatenate([X0.ravel(), med]),
                  s.scale_px, s.max_iter)
    out = np.full_like(points, np.nan)
    out[pr.var >= 0] = z[:3 * pr.n_points].reshape(-1, 3)
    return out


def refine_points(projections: FloatArray, points: FloatArray, used: BoolArray,
                  points_2d: FloatArray, weights: FloatArray, fps: float,
                  settings: RefineSettings | None = None, *, bones=REFINE_BONES,
                  symmetric: bool = True) -> FloatArray:
    """Adjust a take's landmarks to their views, smooth motion and steady limb lengths.

    Parameters
    ----------
    projections : ndarray of shape (C, 3, 4)
        Pinhole projection matrices (of undistorted pixels).
    points : ndarray of shape (F, L, 3)
        Initial points (metres); NaN landmarks are left out and stay NaN.
    used : ndarray of shape (C, F, L), bool
        Views each landmark was triangulated from (the reprojection terms).
    points_2d : ndarray of shape (C, F, L, 2)
        Undistorted pixels, with the same left/right labels as ``points``.
    weights : ndarray of shape (C, F, L)
        View weights (visibility); 0 drops a view.
    fps : float
        Frame rate (sets the window length in frames).
    settings : RefineSettings, optional
    bones : sequence of (Landmark, Landmark)
        Bones held to a per-window length.
    symmetric : bool
        Tie each left bone's length softly to its right twin.

    Returns
    -------
    points : ndarray of shape (F, L, 3)
    """
    s = settings or RefineSettings()
    pts = np.asarray(points, dtype=np.float64)
    x = np.asarray(points_2d, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    u = np.asarray(used, dtype=bool)
    P = np.asarray(projections, dtype=np.float64)
    C = P.shape[0]
    F, L = pts.shape[:2]
    if (pts.ndim != 3 or pts.shape[2] != 3 or u.shape != (C, F, L) or w.shape != (C, F, L)
            or x.shape != (C, F, L, 2)):
        raise ValueError(f"expected points (F, L, 3), used and weights (C, F, L), points_2d "
                         f"(C, F, L, 2) with C = {C}; got {pts.shape}, {u.shape}, {w.shape}, "
                         f"{x.shape}")
    return refine_in_windows(P, pts, u, lambda a, b: (x[:, a:b], w[:, a:b]), fps, s,
                             bones=bones, symmetric=symmetric)


def refine_in_windows(projections: FloatArray, points: FloatArray, used: BoolArray,
                      views: Callable[[int, int], tuple[FloatArray, FloatArray]], fps: float,
                      settings: RefineSettings | None = None, *, bones=REFINE_BONES,
                      symmetric: bool = True) -> FloatArray:
    """`refine_points` with the views made one window at a time: ``views(a, b)`` returns
    the undistorted pixels (C, b - a, L, 2) and weights (C, b - a, L) of frames a to b, so a
    long take's pixels need not be held twice (checked arrays, as `refine_points` makes)."""
    s = settings or RefineSettings()
    if not fps > 0:
        raise UsageError(f"fps must be positive, got {fps}")
    F = points.shape[0]
    step = max(1, round(s.window_s * fps))
    margin = round(s.overlap_s * fps)
    out = np.full_like(points, np.nan)
    for lo in range(0, F, step):
        hi = min(F, lo + step)
        a, b = max(0, lo - margin), min(F, hi + margin)
        x, w = views(a, b)
        sol = _solve_window(projections, points[a:b], used[:, a:b], x, w, s, bones, symmetric)
        out[lo:hi] = sol[lo - a:hi - a]
    return out
