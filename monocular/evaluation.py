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

import warnings
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from calibration.poses import fit_rigid
from iaso.skeleton import LIMB_JOINTS, Landmark
from kinematics.angles import ANGLE_NAMES, joint_angles
from monocular.camera import project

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


@dataclass(frozen=True)
class PoseModelErrors:
    """A pose model's own errors on one camera, against a reference in that camera's frame
    (`pose_model_errors`): what `monocular.simulate` reproduces.

    depth_rms_m : RMS of the world landmarks' depth relative to the hips minus the
        reference's, each landmark's constant part over the take taken off (where the model
        puts a joint inside the body is its skeleton, not noise).
    depth_corr_s : the lag at which that error's autocorrelation falls under 1/e.
    pixel_median : median distance (pixels) of the 2D landmarks from the reference's
        projections.
    """

    depth_rms_m: float
    depth_corr_s: float
    pixel_median: float


def pose_model_errors(world: FloatArray, pixels: FloatArray, reference: FloatArray,
                      matrix: npt.ArrayLike, fps: float,
                      landmarks: tuple[Landmark, ...] = LIMB_JOINTS) -> PoseModelErrors:
    """The pose model's errors over ``landmarks``: world landmarks (F, 33, 3, hip-centred,
    camera axes), undistorted 2D landmarks (F, 33, 2) and the reference (F, 33, 3) in the
    camera's frame (`PoseModelErrors`)."""
    idx = [int(j) for j in landmarks]
    rel_w = world[:, idx, 2] - pelvis(world)[:, None, 2]
    rel_r = reference[:, idx, 2] - pelvis(reference)[:, None, 2]
    e = rel_w - rel_r
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a landmark never seen
        e = e - np.nanmedian(e, axis=0)
    rms = float(np.sqrt(np.nanmean(e ** 2)))
    F = e.shape[0]
    corr = float("nan")
    for lag in range(1, F // 2):
        a, b = e[:-lag].ravel(), e[lag:].ravel()
        ok = np.isfinite(a) & np.isfinite(b)
        if ok.sum() > 10 and np.corrcoef(a[ok], b[ok])[0, 1] < 1 / np.e:
            corr = lag / fps
            break
    px = np.linalg.norm(pixels[:, idx] - project(reference[:, idx], matrix), axis=-1)
    return PoseModelErrors(rms, corr, float(np.nanmedian(px)))
