"""Rigid poses in pure numpy: batched Rodrigues, composition, averaging and point-set fits.

A pose ``(R, t)`` maps points from a source frame to a target frame: ``x_target = R x + t``.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


def rodrigues(rvecs: FloatArray) -> FloatArray:
    """Rotation vectors to matrices.

    rvecs : ndarray of shape (..., 3) -> ndarray of shape (..., 3, 3).
    """
    r = np.asarray(rvecs, dtype=np.float64)
    theta = np.linalg.norm(r, axis=-1)[..., None, None]
    small = theta < 1e-12
    k = r / np.where(small[..., 0], 1.0, theta[..., 0])
    K = np.zeros((*r.shape[:-1], 3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -k[..., 2], k[..., 1], -k[..., 0]
    K[..., 1, 0], K[..., 2, 0], K[..., 2, 1] = k[..., 2], -k[..., 1], k[..., 0]
    eye = np.broadcast_to(np.eye(3), K.shape)
    R = eye + np.sin(theta) * K + (1 - np.cos(theta)) * (K @ K)
    return np.where(small, eye, R)


def rotvec(R: FloatArray) -> FloatArray:
    """Rotation matrix (3, 3) to rotation vector (3,) (Rodrigues' inverse)."""
    R = np.asarray(R, dtype=np.float64)
    cos = np.clip((np.trace(R) - 1) / 2, -1.0, 1.0)
    theta = float(np.arccos(cos))
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if theta < 1e-9:
        return w / 2
    if np.pi - theta < 1e-6:  # half turn: axis from the symmetric part
        axis = np.sqrt(np.clip((np.diag(R) + 1) / 2, 0, None))
        i = int(np.argmax(axis))
        axis = (R[i] + R[:, i]) / 2 / max(axis[i], 1e-12)
        axis[i] = np.sqrt(max((R[i, i] + 1) / 2, 0))
        return theta * axis / np.linalg.norm(axis)
    return theta * w / (2 * np.sin(theta))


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
