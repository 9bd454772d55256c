"""Posture features that do not depend on where the cameras stand.

Every feature is an angle between body segments or between a segment and the up axis, or a
length ratio along the up axis, so rotating the whole pose about the up axis, moving it, or
expressing it in another frame (with that frame's up axis) leaves the features unchanged.
Per-side features are averaged over the sides that are present, so one hidden leg still
gives a full feature vector; a feature whose landmarks are missing on both sides is NaN.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from iaso.errors import UsageError
from iaso.session import UP_AXES
from iaso.skeleton import Landmark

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

_SIDES = ("LEFT", "RIGHT")


def up_vector(up_axis: str) -> FloatArray:
    """Unit vector of an up axis such as ``"+z"`` or ``"-y"``.

    Raises
    ------
    UsageError
        When ``up_axis`` is not one of `iaso.session.UP_AXES`.
    """
    if up_axis not in UP_AXES:
        raise UsageError(f"up axis must be one of {', '.join(UP_AXES)}, got {up_axis!r}")
    v = np.zeros(3)
    v["xyz".index(up_axis[1])] = 1.0 if up_axis[0] == "+" else -1.0
    return v


def _angle_deg(a: FloatArray, b: FloatArray) -> FloatArray:
    """Angle between vectors of shape (..., 3), NaN where either is missing or zero."""
    na = np.linalg.norm(a, axis=-1)
    nb = np.linalg.norm(b, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.sum(a * b, axis=-1) / (na * nb)
    return np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))


def _nanmean_sides(values: list[FloatArray]) -> FloatArray:
    stack = np.stack(values)
    count = np.sum(~np.isnan(stack), axis=0)
    total = np.nansum(stack, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / np.maximum(count, 1), np.nan)


def _side_features(p: FloatArray, side: str, up: FloatArray) -> list[FloatArray]:
    hip = p[:, Landmark[f"{side}_HIP"]]
    knee = p[:, Landmark[f"{side}_KNEE"]]
    ankle = p[:, Landmark[f"{side}_ANKLE"]]
    shoulder = p[:, Landmark[f"{side}_SHOULDER"]]
    thigh = knee - hip
    shank = ankle - knee
    leg_m = np.linalg.norm(thigh, axis=-1) + np.linalg.norm(shank, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        pelvis = ((hip - ankle) @ up) / leg_m
    return [
        _angle_deg(thigh, shank),
        _angle_deg(shoulder - hip, -thigh),
        _angle_deg(thigh, -up),
        _angle_deg(shank, -up),
        pelvis,
    ]


def _trunk(p: FloatArray, up: FloatArray) -> FloatArray:
    """Trunk inclination from the hip and shoulder midpoints, or one side when the other is
    missing (the side segments are parallel to the midline in an upright trunk)."""
    hips = p[:, [Landmark.LEFT_HIP, Landmark.RIGHT_HIP]]
    shoulders = p[:, [Landmark.LEFT_SHOULDER, Landmark.RIGHT_SHOULDER]]
    both = ~np.isnan(hips).any(-1).any(-1) & ~np.isnan(shoulders).any(-1).any(-1)
    mid = _angle_deg(shoulders.mean(axis=1) - hips.mean(axis=1), up)
    per_side = _nanmean_sides([_angle_deg(shoulders[:, i] - hips[:, i], up) for i in (0, 1)])
    return np.where(both, mid, per_side)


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
    sides = [_side_features(p, s, up) for s in _SIDES]
    knee, hip, thigh, shank, pelvis = (
        _nanmean_sides([sides[0][j], sides[1][j]]) for j in range(5)
    )
    out = np.stack([knee, hip, thigh, shank, _trunk(p, up), pelvis], axis=-1)
    return out[0] if single else out
