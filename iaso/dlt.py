"""N-view linear triangulation (DLT), weighted, batched over any number of points.

Method: Hartley & Zisserman, *Multiple View Geometry*, 2nd ed., section 12.2. Each view
contributes the two rows ``w * (x p3 - p1)`` and ``w * (y p3 - p2)``; the point is the
right singular vector of the stacked rows A (2C x 4) with the smallest singular value. With
all weights 1 and two views this is exactly what OpenCV's ``triangulatePoints`` solves.

`triangulate` solves it one of two ways, the same answer to floating-point precision:

- ``"svd"``: ``numpy.linalg.svd`` of every point's A, which costs a few microseconds per
  point in call overhead alone; the faster for small batches (live frames).
- ``"adjugate"``: that vector is the eigenvector of the smallest eigenvalue of the 4x4
  normal matrix ``M = A^T A``, which is the dominant eigenvector of ``adj(M)`` (eigenvalues
  ``prod(lambda) / lambda_i``). M comes from one small matrix product of per-view
  constants with ``w^2 (1, x, y, x^2 + y^2)`` (no DLT rows are stored) and its adjugate is
  formed component-wise over all points at once (points on the last axis); the adjugate is
  squared a few times, so that power iterations converge at the rate
  ``(lambda_1 / lambda_2) ** 16`` even for noisy points; points that have not converged to
  ``tol`` (nearly degenerate geometry) are solved with the SVD.

``"auto"`` (the default) takes the SVD below `SMALL` points and the adjugate above.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
Method = Literal["auto", "svd", "adjugate"]

#: Points solved together by the adjugate: small enough for its ~60 work arrays to stay in
#: cache.
CHUNK = 4096
#: Below this many points "auto" takes the per-point SVD. It is faster than the adjugate's
#: ~700 small array operations up to ~130 points (4 cameras), and the limit is higher on
#: purpose: a live take fuses at most 16 instants (16 x 33 = 528 points) per call
#: (`capture.consumer`), and with the SVD for all of them fusing instants together or one
#: by one gives the same bits, so the robot's fuser and ``iaso record`` write identical 3D.
SMALL = 1024


def triangulate(
    projections: FloatArray, points_2d: FloatArray, weights: FloatArray | None = None, *,
    method: Method = "auto", squarings: int = 4, iterations: int = 2, tol: float = 1e-12,
) -> FloatArray:
    """Triangulate points seen by C cameras.

    Parameters
    ----------
    projections : ndarray of shape (C, 3, 4)
        Projection matrices mapping homogeneous world points to the image coordinates
        in which ``points_2d`` are given (undistorted pixels with ``K [R|t]``).
    points_2d : ndarray of shape (C, ..., 2)
        Image points; NaN where a camera did not see the point.
    weights : ndarray of shape (C, ...), optional
        Non-negative weight of each view (e.g. landmark visibility); 0 leaves a view out.
        Default 1 for every finite point.
    method : {"auto", "svd", "adjugate"}
        How the DLT is solved (module docstring); "auto" by the number of points.
    squarings, iterations, tol
        The adjugate's: times adj(M) is squared, power iterations before the convergence
        check, and the largest change of the unit eigenvector in the last iteration to
        accept it (points above are solved with the SVD).

    Returns
    -------
    points_3d : ndarray of shape (..., 3)
        NaN where fewer than two views have a finite point and a positive weight.
    """
    P, x, w = _check(projections, points_2d, weights)
    if method not in ("auto", "svd", "adjugate"):
        raise ValueError(f"method must be 'auto', 'svd' or 'adjugate', got {method!r}")
    C = P.shape[0]
    batch = x.shape[1:-1]
    x = x.reshape(C, -1, 2)
    w = w.reshape(C, -1)
    if method == "svd" or (method == "auto" and x.shape[1] < SMALL):
        return _svd(P, x, w).reshape(*batch, 3)
    # x and y planes (C, n) apart: each chunk then reads contiguous rows
    xs = np.moveaxis(x, -1, 0).copy()
    out = np.empty((xs.shape[2], 3))
    K = _normal_coefficients(P)
    for lo in range(0, xs.shape[2], CHUNK):  # chunks that stay in cache
        sl = slice(lo, lo + CHUNK)
        out[sl] = _adjugate_chunk(P, K, xs[:, :, sl], w[:, sl], squarings, iterations, tol)
    return out.reshape(*batch, 3)


def _check(projections: FloatArray, points_2d: FloatArray, weights: FloatArray | None):
    P = np.asarray(projections, dtype=np.float64)
    x = np.asarray(points_2d, dtype=np.float64)
    if P.ndim != 3 or P.shape[1:] != (3, 4):
        raise ValueError(f"projections must have shape (C, 3, 4), got {P.shape}")
    if x.ndim < 2 or x.shape[0] != P.shape[0] or x.shape[-1] != 2:
        raise ValueError(
            f"points_2d must have shape (C, ..., 2) with C={P.shape[0]}, got {x.shape}"
        )
    if weights is None:
        w = np.ones(x.shape[:-1])
    else:
        w = np.asarray(weights, dtype=np.float64)
        if w.shape != x.shape[:-1]:
            raise ValueError(f"weights must have shape {x.shape[:-1]}, got {w.shape}")
    return P, x, w


def _svd(P: FloatArray, x: FloatArray, w: FloatArray) -> FloatArray:
    """DLT by one SVD per point: x (C, n, 2), w (C, n) -> (n, 3)."""
    usable = np.isfinite(x).all(axis=-1) & np.isfinite(w) & (w > 0)
    w = np.where(usable, w, 0.0)
    x = np.where(usable[..., None], x, 0.0)
    # rows (n, C, 2, 4): w (x p3 - p1), w (y p3 - p2)
    rows = x.transpose(1, 0, 2)[..., None] * P[None, :, 2:3, :] - P[None, :, :2, :]
    A = (w.T[:, :, None, None] * rows).reshape(x.shape[1], -1, 4)
    ok = usable.sum(axis=0) >= 2
    out = np.full((A.shape[0], 3), np.nan)
    if ok.any():
        _, _, vt = np.linalg.svd(A[ok])
        with np.errstate(divide="ignore", invalid="ignore"):
            out[ok] = vt[:, -1, :3] / vt[:, -1, 3:4]
    return out


#: Index pairs (i, j), i <= j, of the 10 distinct entries of the symmetric 4x4 M.
_UPPER = [(i, j) for i in range(4) for j in range(i, 4)]


def _normal_coefficients(P: FloatArray) -> FloatArray:
    """Constants K (10, 4C) with M = K @ S, S = per camera w^2 (1, x, y, x^2 + y^2).

    The DLT rows of a view are w (x p3 - p1) and w (y p3 - p2) (p_r: row r of its
    projection), so its share of M_ij = sum rows_i rows_j is
    w^2 [(p1i p1j + p2i p2j) - x (p3i p1j + p1i p3j) - y (p3i p2j + p2i p3j)
    + (x^2 + y^2) p3i p3j]: one small matrix product forms M for all points, without
    the (2C, 4, n) rows.
    """
    C = P.shape[0]
    K = np.empty((10, 4 * C))
    for k, (i, j) in enumerate(_UPPER):
        p1, p2, p3 = P[:, 0], P[:, 1], P[:, 2]
        K[k, 0::4] = p1[:, i] * p1[:, j] + p2[:, i] * p2[:, j]
        K[k, 1::4] = -(p3[:, i] * p1[:, j] + p1[:, i] * p3[:, j])
        K[k, 2::4] = -(p3[:, i] * p2[:, j] + p2[:, i] * p3[:, j])
        K[k, 3::4] = p3[:, i] * p3[:, j]
    return K


def _normal_matrix(K: FloatArray, px: FloatArray, py: FloatArray,
                   w: FloatArray) -> list[list[FloatArray]]:
    """Pixels px, py (C, n), weights w (C, n) -> symmetric M as nested lists of (n,)."""
    C, n = w.shape
    S = np.empty((C, 4, n))
    w2 = np.multiply(w, w, out=S[:, 0])
    np.multiply(w2, px, out=S[:, 1])
    np.multiply(w2, py, out=S[:, 2])
    S[:, 3] = S[:, 1] * px + S[:, 2] * py
    M10 = K @ S.reshape(4 * C, n)
    M = [[None] * 4 for _ in range(4)]
    for k, (i, j) in enumerate(_UPPER):
        M[i][j] = M[j][i] = M10[k]
    return M


def _scaled(m: list[list[FloatArray]], factor: FloatArray) -> list[list[FloatArray]]:
    """Symmetric component-wise 4x4 matrices times per-point factors."""
    out = [[None] * 4 for _ in range(4)]
    for i in range(4):
        for j in range(i, 4):
            out[i][j] = out[j][i] = m[i][j] * factor
    return out


def _adjugate(m: list[list[FloatArray]]) -> list[list[FloatArray]]:
    """Adjugate of symmetric 4x4 matrices given component-wise (Laplace expansion in 2x2
    minors)."""
    s0 = m[0][0] * m[1][1] - m[1][0] * m[0][1]
    s1 = m[0][0] * m[1][2] - m[1][0] * m[0][2]
    s2 = m[0][0] * m[1][3] - m[1][0] * m[0][3]
    s3 = m[0][1] * m[1][2] - m[1][1] * m[0][2]
    s4 = m[0][1] * m[1][3] - m[1][1] * m[0][3]
    s5 = m[0][2] * m[1][3] - m[1][2] * m[0][3]
    c5 = m[2][2] * m[3][3] - m[3][2] * m[2][3]
    c4 = m[2][1] * m[3][3] - m[3][1] * m[2][3]
    c3 = m[2][1] * m[3][2] - m[3][1] * m[2][2]
    c2 = m[2][0] * m[3][3] - m[3][0] * m[2][3]
    c1 = m[2][0] * m[3][2] - m[3][0] * m[2][2]
    # M is symmetric, so is its adjugate: the upper triangle is enough
    a00 = m[1][1] * c5 - m[1][2] * c4 + m[1][3] * c3
    a01 = -m[0][1] * c5 + m[0][2] * c4 - m[0][3] * c3
    a02 = m[3][1] * s5 - m[3][2] * s4 + m[3][3] * s3
    a03 = -m[2][1] * s5 + m[2][2] * s4 - m[2][3] * s3
    a11 = m[0][0] * c5 - m[0][2] * c2 + m[0][3] * c1
    a12 = -m[3][0] * s5 + m[3][2] * s2 - m[3][3] * s1
    a13 = m[2][0] * s5 - m[2][2] * s2 + m[2][3] * s1
    a22 = m[3][0] * s4 - m[3][1] * s2 + m[3][3] * s0
    a23 = -m[2][0] * s4 + m[2][1] * s2 - m[2][3] * s0
    a33 = m[2][0] * s3 - m[2][1] * s1 + m[2][2] * s0
    return [[a00, a01, a02, a03], [a01, a11, a12, a13], [a02, a12, a22, a23],
            [a03, a13, a23, a33]]


def _square(a: list[list[FloatArray]]) -> list[list[FloatArray]]:
    """a @ a for symmetric 4x4 matrices given component-wise.

    Not rescaled: `_power` squares an adjugate of unit trace, positive semi-definite, so
    its entries stay <= 1 and its largest eigenvalue >= 1/4 (no overflow, and the dominant
    part cannot underflow in a few squarings); the eigenvector is normalised at the end.
    """
    b = [[None] * 4 for _ in range(4)]
    for i in range(4):
        for j in range(i, 4):
            t = a[i][0] * a[0][j]
            t += a[i][1] * a[1][j]
            t += a[i][2] * a[2][j]
            t += a[i][3] * a[3][j]
            b[i][j] = b[j][i] = t
    return b


def _normalised(v: list[FloatArray]) -> list[FloatArray]:
    with np.errstate(invalid="ignore", divide="ignore"):
        inv = 1.0 / np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3])
    return [c * inv for c in v]


def _power(adj: list[list[FloatArray]], squarings: int,
           iterations: int) -> tuple[FloatArray, FloatArray]:
    """Dominant eigenvector (4, N) of adj and the change in the last iteration (N,).

    Squaring adj ``squarings`` times raises the convergence ratio to the power 2**squarings
    per iteration, so even noisy points (ratio ~0.2) converge in two iterations.
    """
    b = adj
    for _ in range(squarings):
        b = _square(b)
    # start from column 3, b e_3 ~ u u_3: the homogeneous coordinate u_3 of a finite
    # point is never 0, so the start cannot be orthogonal to the eigenvector sought
    v = _normalised([b[i][3] for i in range(4)])
    change = np.full(v[0].shape, np.inf)
    for _ in range(iterations):  # b is positive semi-definite: b v keeps v's sign
        new = _normalised([b[i][0] * v[0] + b[i][1] * v[1] + b[i][2] * v[2]
                           + b[i][3] * v[3] for i in range(4)])
        change = np.maximum(np.maximum(np.abs(new[0] - v[0]), np.abs(new[1] - v[1])),
                            np.maximum(np.abs(new[2] - v[2]), np.abs(new[3] - v[3])))
        v = new
    return np.stack(v), change


def _adjugate_chunk(P, K, xs, w, squarings, iterations, tol) -> FloatArray:
    """DLT of the points of one chunk: xs (2, C, n) pixel x and y planes, w (C, n)."""
    usable = np.isfinite(xs[0]) & np.isfinite(xs[1]) & np.isfinite(w) & (w > 0)
    ok = usable.sum(axis=0) >= 2
    w = np.where(usable, w, 0.0)
    px, py = np.where(usable, xs[0], 0.0), np.where(usable, xs[1], 0.0)
    M = _normal_matrix(K, px, py, w)
    with np.errstate(divide="ignore", invalid="ignore"):  # unusable points: NaN, masked
        adj = _adjugate(M)  # degree 3 in M: no overflow for any sensible pixels and weights
        adj = _scaled(adj, 1.0 / (adj[0][0] + adj[1][1] + adj[2][2] + adj[3][3]))
        v, change = _power(adj, squarings, iterations)
    redo = ok & ~(change <= tol)
    with np.errstate(divide="ignore", invalid="ignore"):
        X = (v[:3] * (1.0 / v[3])).T
    out = np.where((ok & ~redo)[:, None], X, np.nan)
    if redo.any():
        out[redo] = _svd(P, np.stack([px[:, redo], py[:, redo]], axis=-1), w[:, redo])
    return out
