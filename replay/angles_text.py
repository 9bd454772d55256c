"""The current joint angles as the few text lines the replay shows beside the stickman."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from kinematics.angles import ANGLE_NAMES

#: (label, left column, right column or None for a one-value row).
ROWS = (
    ("hip flexion", "left_hip_flexion_deg", "right_hip_flexion_deg"),
    ("hip abduction", "left_hip_abduction_deg", "right_hip_abduction_deg"),
    ("knee flexion", "left_knee_flexion_deg", "right_knee_flexion_deg"),
    ("ankle dorsiflex.", "left_ankle_dorsiflexion_deg", "right_ankle_dorsiflexion_deg"),
    ("shoulder flexion", "left_shoulder_flexion_deg", "right_shoulder_flexion_deg"),
    ("elbow flexion", "left_elbow_flexion_deg", "right_elbow_flexion_deg"),
    ("trunk flexion", "trunk_flexion_deg", None),
    ("trunk lean (R+)", "trunk_lateral_lean_deg", None),
    ("trunk rotation", "trunk_rotation_deg", None),
    ("pelvic obliquity", "pelvis_obliquity_deg", None),
)
_INDEX = {n: i for i, n in enumerate(ANGLE_NAMES)}


def _deg(v: float) -> str:
    return "   --" if v != v else f"{round(v):5d}"  # round(): no "-0"


def angle_lines(angles: npt.ArrayLike) -> list[str]:
    """Fixed-width lines (for a monospace font) of one frame's angles (K,) in
    `kinematics.angles.ANGLE_NAMES` order: a header, then one row per joint (degrees,
    ``--`` where undefined)."""
    a = np.asarray(angles, dtype=float)
    lines = [f"{'angles (deg)':16s}     L     R"]
    for label, left, right in ROWS:
        if right is None:
            lines.append(f"{label:16s} {_deg(a[_INDEX[left]])}")
        else:
            lines.append(f"{label:16s} {_deg(a[_INDEX[left]])} {_deg(a[_INDEX[right]])}")
    return lines
