"""The DLT of `triangulation.dlt` solved without one LAPACK call per point.

`triangulation.dlt.triangulate` stacks each point's DLT rows into A (2C x 4) and takes the
right singular vector of the smallest singular value through ``numpy.linalg.svd``, which
costs a few microseconds per point in call overhead alone. That vector is the eigenvector of
the smallest eigenvalue of the 4x4 normal matrix ``M = A^T A``, which is the dominant
eigenvector of ``adj(M)`` (eigenvalues ``prod(lambda) / lambda_i``). Here M and its adjugate
are formed component-wise over all points at once (points on the last axis); the adjugate
is squared a few times, so that power iterations converge at the rate
``(lambda_1 / lambda_2) ** 16`` even for noisy points; points that have not
converged to ``tol`` (nearly degenerate geometry) are re-solved with the SVD, so the result
equals `triangulation.dlt.triangulate` to floating-point precision. Small batches (live
frames) go straight to the SVD, which is faster there.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from triangulation.dlt import _check, triangulate

FloatArray = npt.NDArray[np.float64]

#: Points solved together: small enough for the ~60 work arrays to stay in cache.
CHUNK = 4096
#: Below this many points the per-point SVD is faster than ~700 small array operations
#: (measured crossover ~130 points for 4 cameras).
SMALL = 128


def _normal_matrix(rows: FloatArray) -> list[list[FloatArray]]:
    """rows (K, 4, N) -> symmetric M as nested lists of (N,) arrays."""
    M = [[None] * 4 for _ in range(4)]
    for i in range(4):
        for j in range(i, 4):
            M[i][j] = M[j][i] = np.einsum("kn,kn->n", rows[:, i], rows[:, j])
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
    """a @ a for symmetric 4x4 matrices given component-wise, scaled to unit trace."""
    b = [[None] * 4 for _ in range(4)]
    for i in range(4):
        for j in range(i, 4):
            b[i][j] = (a[i][0] * a[0][j] + a[i][1] * a[1][j] + a[i][2] * a[2][j]
                       + a[i][3] * a[3][j])
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / (b[0][0] + b[1][1] + b[2][2] + b[3][3])
    for i in range(4):
        for j in range(i, 4):
            b[i][j] *= inv
            b[j][i] = b[i][j]
    return b


def _power(adj: list[list[FloatArray]], squarings: int,
           iterations: int) -> tuple[FloatArray, FloatArray]:
    """Dominant eigenvector (4, N) of adj and the change in the last iteration (N,).

    Squaring adj ``squarings`` times raises the convergence ratio to the power 2**squarings
    per iteration, so even noisy points (ratio ~0.2) converge in two iterations.
    """
    b = adj
    for _ in range(squarings):
        b = _square(b)
    diag = np.abs(np.stack([b[i][i] for i in range(4)]))
    start = np.argmax(diag, axis=0)
    v = np.stack([np.choose(start, [b[i][k] for k in range(4)]) for i in range(4)])
    with np.errstate(invalid="ignore", divide="ignore"):
        v /= np.linalg.norm(v, axis=0)
    change = np.full(v.shape[1], np.inf)
    for _ in range(iterations):  # b is positive semi-definite: b v keeps v's sign
        new = np.stack([b[i][0] * v[0] + b[i][1] * v[1] + b[i][2] * v[2]
                        + b[i][3] * v[3] for i in range(4)])
        with np.errstate(invalid="ignore", divide="ignore"):
            new /= np.sqrt(np.einsum("in,in->n", new, new))
        change = np.abs(new - v).max(axis=0)
        v = new
    return v, change


def triangulate_fast(projections: FloatArray, points_2d: FloatArray,
                     weights: FloatArray | None = None, *, squarings: int = 4,
                     iterations: int = 2, tol: float = 1e-12) -> FloatArray:
    """Same inputs, outputs and solution as `triangulation.dlt.triangulate`, batched in
    numpy arithmetic instead of per-point SVD calls.

    Parameters
    ----------
    projections : ndarray of shape (C, 3, 4)
    points_2d : ndarray of shape (C, ..., 2)
        Image points; NaN where a camera did not see the point.
    weights : ndarray of shape (C, ...), optional
        Non-negative view weights; 0 leaves a view out. Default 1 for every finite point.
    squarings : int
        Times adj(M) is squared before the power iterations.
    iterations : int
        Power iterations before the convergence check.
    tol : float
        Largest change of the unit eigenvector in the last iteration to accept it; points
        above are solved with the SVD.

    Returns
    -------
    points_3d : ndarray of shape (..., 3)
        NaN where fewer than two views have a finite point and a positive weight.
    """
    P, x, w = _check(projections, points_2d, weights)
    C = P.shape[0]
    batch = x.shape[1:-1]
    if int(np.prod(batch)) < SMALL:
        return triangulate(P, x, w)
    x = x.reshape(C, -1, 2)
    w = w.reshape(C, -1)
    usable = np.isfinite(x).all(axis=-1) & np.isfinite(w) & (w > 0)
    w = np.where(usable, w, 0.0)
    x = np.where(usable[..., None], x, 0.0)
    ok = usable.sum(axis=0) >= 2
    out = np.full((x.shape[1], 3), np.nan)
    for lo in range(0, x.shape[1], CHUNK):  # chunks that stay in cache
        sl = slice(lo, lo + CHUNK)
        out[sl] = _solve_chunk(P, x[:, sl], w[:, sl], ok[sl], squarings, iterations, tol)
    return out.reshape(*batch, 3)


def _solve_chunk(P, x, w, ok, squarings, iterations, tol) -> FloatArray:
    """DLT of the points of one chunk: x (C, n, 2), w (C, n) zeroed where unusable."""
    C, n = w.shape
    # DLT rows w * (x p3 - p1), w * (y p3 - p2) as (2C, 4, n): points last, contiguous
    rows = np.empty((2 * C, 4, n))
    for c in range(C):
        for r in range(2):
            xr = x[c, :, r]
            for k in range(4):
                rows[2 * c + r, k] = w[c] * (xr * P[c, 2, k] - P[c, r, k])
    M = _normal_matrix(rows)
    with np.errstate(divide="ignore", invalid="ignore"):  # unusable points: NaN, masked
        M = _scaled(M, 1.0 / (M[0][0] + M[1][1] + M[2][2] + M[3][3]))
        adj = _adjugate(M)
        adj = _scaled(adj, 1.0 / (adj[0][0] + adj[1][1] + adj[2][2] + adj[3][3]))
        v, change = _power(adj, squarings, iterations)
    redo = ok & ~(change <= tol)
    out = np.full((n, 3), np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        X = (v[:3] / v[3]).T
    good = ok & ~redo
    out[good] = X[good]
    if redo.any():
        A = np.moveaxis(rows[:, :, redo], -1, 0)
        _, _, vt = np.linalg.svd(A)
        with np.errstate(divide="ignore", invalid="ignore"):
            out[redo] = vt[:, -1, :3] / vt[:, -1, 3:4]
    return out
