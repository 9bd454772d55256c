"""Rigid poses in pure numpy: composition, averaging and point-set fits (rotation vectors and
matrices convert with ``scipy.spatial.transform.Rotation``).

A pose ``(R, t)`` maps points from a source frame to a target frame: ``x_target = R x + t``.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


def invert(R: FloatArray, t: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The inverse pose: ``(R^T, -R^T t)``."""
    return R.T, -R.T @ t


def compose(Ra: FloatArray, ta: FloatArray, Rb: FloatArray,
            tb: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Pose a after pose b: ``x -> Ra (Rb x + tb) + ta``."""
    return Ra @ Rb, Ra @ tb + ta


def average_rotation(Rs: FloatArray) -> FloatArray:
    """Chordal L2 mean of rotations, Rs of shape (N, 3, 3) -> (3, 3)."""
    U, _, Vt = np.linalg.svd(np.asarray(Rs).sum(axis=0))
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))])
    return U @ D @ Vt


def angle_deg(Ra: FloatArray, Rb: FloatArray) -> float:
    """Angle of the rotation taking Rb to Ra, in degrees."""
    cos = (np.trace(Ra @ Rb.T) - 1) / 2
    return float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))


def fit_rigid(source: FloatArray, target: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Least-squares rotation and translation with ``target ≈ R source + t`` (Kabsch).

    source, target : ndarray of shape (N, 3), N >= 3, not all collinear. For coplanar
    points the fit is still unique because R is a rotation (det +1), not a reflection.
    """
    src = np.asarray(source, dtype=np.float64)
    dst = np.asarray(target, dtype=np.float64)
    if src.shape != dst.shape or src.ndim != 2 or src.shape[1] != 3 or src.shape[0] < 3:
        raise ValueError(f"source and target must both be (N>=3, 3), got {src.shape}, {dst.shape}")
    cs, cd = src.mean(axis=0), dst.mean(axis=0)
    U, _, Vt = np.linalg.svd((dst - cd).T @ (src - cs))
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))])
    R = U @ D @ Vt
    return R, cd - R @ cs
