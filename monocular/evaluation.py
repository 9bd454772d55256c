"""Scoring one camera's 3D against a reference of the same take (``scripts/evaluate_monocular.py``).

A single camera's result and the reference (several cameras triangulated) live in different
frames; what is compared, and how:

* positions without alignment: the reference brought into the camera's frame by that
  camera's calibrated pose, the single camera's result as it placed itself there;
* positions after one rigid alignment for the whole take (Kabsch over every landmark of
  ``ALIGN_LANDMARKS`` in every frame; rotation and translation, no scale): what is left is
  the shape and the motion, not where the camera thinks it stands;
* joint angles (`kinematics.angles`), which no frame changes, except the trunk's to the
  vertical: each result with its own up axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from calibration.poses import fit_rigid
from iaso.skeleton import LIMB_JOINTS, Landmark
from kinematics.angles import ANGLE_NAMES, joint_angles

FloatArray = npt.NDArray[np.float64]
ALIGN_LANDMARKS: tuple[Landmark, ...] = LIMB_JOINTS
HIPS = (Landmark.LEFT_HIP, Landmark.RIGHT_HIP)


def pelvis(points: FloatArray) -> FloatArray:
    """Mid-hip point (F, 3) of landmarks (F, 33, 3)."""
    return 0.5 * (points[:, HIPS[0]] + points[:, HIPS[1]])


def rigid_alignment(points: FloatArray, reference: FloatArray,
                    landmarks: tuple[Landmark, ...] = ALIGN_LANDMARKS) -> FloatArray:
    """``points`` (F, 33, 3) moved by the one rigid transform that best fits their
    ``landmarks`` over the whole take to the reference's (F, 33, 3); same shape."""
    idx = [int(j) for j in landmarks]
    a = points[:, idx].reshape(-1, 3)
    b = reference[:, idx].reshape(-1, 3)
    ok = np.isfinite(a).all(-1) & np.isfinite(b).all(-1)
    R, t = fit_rigid(a[ok], b[ok])
    return points @ R.T + t


@dataclass(frozen=True)
class Distances:
    """Median and 90th percentile (metres) of distances, and how many were finite."""

    median: float
    p90: float
    n: int

    @classmethod
    def of(cls, d: npt.ArrayLike) -> Distances:
        d = np.asarray(d, dtype=np.float64).ravel()
        d = d[np.isfinite(d)]
        if d.size == 0:
            return cls(float("nan"), float("nan"), 0)
        return cls(float(np.median(d)), float(np.percentile(d, 90)), int(d.size))


def angle_errors(points: FloatArray, up_axis: str, reference: FloatArray, reference_up: str,
                 names: tuple[str, ...]) -> FloatArray:
    """Signed errors (F, K) of the joint angles ``names`` against the reference's (NaN where
    either is missing), to pool over cameras."""
    cols = [ANGLE_NAMES.index(n) for n in names]
    return joint_angles(points, up_axis)[:, cols] - joint_angles(reference, reference_up)[:, cols]


def rmse(errors: npt.ArrayLike) -> FloatArray:
    """Root mean square over axis 0 (frames), NaN ignored: errors (F, K) -> (K,)."""
    e = np.asarray(errors, dtype=np.float64)
    n = np.isfinite(e).sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > 0, np.sqrt(np.nansum(e ** 2, axis=0) / n), np.nan)
