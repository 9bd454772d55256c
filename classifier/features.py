"""Posture features that do not depend on where the cameras stand.

Every feature is an angle between body segments or between a segment and the up axis, or a
length ratio along the up axis, so rotating the whole pose about the up axis, moving it, or
expressing it in another frame (with that frame's up axis) leaves the features unchanged.
Per-side features are averaged over the sides that are present, so one hidden leg still
gives a full feature vector; a feature whose landmarks are missing on both sides is NaN.

The knee flexion is the size of `kinematics.angles`' knee flexion (docs/angles.md) and the
trunk inclination its ``trunk_inclination_deg`` where all four trunk landmarks are there.
The hip flexion is not the shared (pelvis-frame, signed) one: it is the 3D angle between
the thigh and the same side's hip-to-shoulder line, the feature the shipped samples and
the evaluation were made with.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from iaso.skeleton import Landmark
from kinematics.angles import angle_between_deg, up_vector

FloatArray = npt.NDArray[np.float64]

#: Column order of the feature matrix (degrees for angles; ``pelvis_height`` is a ratio).
FEATURE_NAMES: tuple[str, ...] = (
    "knee_flexion_deg",      # 0 straight leg, ~90 seated
    "hip_flexion_deg",       # 0 trunk in line with thigh, ~90 seated upright
    "thigh_inclination_deg",  # thigh to the down direction: 0 standing, ~90 seated
    "shank_inclination_deg",  # shank to the down direction
    "trunk_inclination_deg",  # hips->shoulders to the up direction
    "pelvis_height",          # hip above ankle along up, over thigh + shank length
)
N_FEATURES = len(FEATURE_NAMES)


def _side_mean(values: FloatArray) -> FloatArray:
    """Mean over the last axis (the two sides) of what is present; NaN if neither is."""
    present = ~np.isnan(values)
    count = present.sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, np.where(present, values, 0.0).sum(axis=-1) / count, np.nan)


#: (segment end, segment start) landmarks per side: [left, right].
_JOINTS = np.array([
    [Landmark.LEFT_HIP, Landmark.RIGHT_HIP],
    [Landmark.LEFT_KNEE, Landmark.RIGHT_KNEE],
    [Landmark.LEFT_ANKLE, Landmark.RIGHT_ANKLE],
    [Landmark.LEFT_SHOULDER, Landmark.RIGHT_SHOULDER],
])


def _features(p: FloatArray, up: FloatArray) -> FloatArray:
    """Features of poses (N, 33, 3); both sides computed at once, then averaged."""
    hip, knee, ankle, shoulder = (p[:, _JOINTS[j]] for j in range(4))  # (N, 2, 3) each
    thigh, shank, trunk = knee - hip, ankle - knee, shoulder - hip
    down = np.broadcast_to(-up, thigh.shape)
    first = np.stack([thigh, trunk, thigh, shank, trunk], axis=1)  # (N, 5, 2, 3)
    second = np.stack([shank, -thigh, down, down, -down], axis=1)
    angles = angle_between_deg(first, second)  # knee, hip, thigh, shank, trunk per side
    leg_m = np.sqrt(np.einsum("nsi,nsi->ns", thigh, thigh)) + np.sqrt(
        np.einsum("nsi,nsi->ns", shank, shank))
    with np.errstate(invalid="ignore", divide="ignore"):
        pelvis = ((hip - ankle) @ up) / leg_m  # (N, 2)
    per_side = _side_mean(np.concatenate([angles, pelvis[:, None]], axis=1))  # (N, 6)
    # The trunk from the hip and shoulder midpoints when all four are there (the side
    # segments are parallel to the midline only in an upright trunk).
    mid = angle_between_deg(shoulder.mean(axis=1) - hip.mean(axis=1), up)
    per_side[:, 4] = np.where(np.isnan(mid), per_side[:, 4], mid)
    return per_side


def posture_features(points: npt.ArrayLike, up_axis: str) -> FloatArray:
    """Camera-placement-invariant posture features of 3D poses.

    Parameters
    ----------
    points : array of shape (N, 33, 3) or (33, 3)
        Landmarks in any metric frame; NaN where missing.
    up_axis : str
        One of ``+x, -x, +y, -y, +z, -z``: the direction opposite gravity in that frame.

    Returns
    -------
    features : ndarray of shape (N, 6) or (6,)
        Columns as in `FEATURE_NAMES`; NaN where the landmarks needed are missing on both
        sides.
    """
    up = up_vector(up_axis)
    p = np.asarray(points, dtype=np.float64)
    single = p.ndim == 2
    if single:
        p = p[None]
    if p.ndim != 3 or p.shape[1:] != (len(Landmark), 3):
        raise ValueError(f"points must have shape (N, 33, 3) or (33, 3), got {p.shape}")
    out = _features(p, up)
    return out[0] if single else out
