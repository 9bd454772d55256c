"""A skeleton built from known joint angles (the definitions of ``docs/angles.md``).

World frame z up; the person faces +x, so their right is -y. Every landmark an angle needs
is placed from the angles given, so `kinematics.angles.joint_angles` must return them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from iaso.skeleton import N_LANDMARKS, Landmark

UP = np.array([0.0, 0.0, 1.0])
HEADING_RIGHT = np.array([0.0, -1.0, 0.0])
HEADING_ANTERIOR = np.cross(UP, HEADING_RIGHT)  # +x


def _rad(deg: float) -> float:
    return float(np.radians(deg))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _perp(v: np.ndarray, axis: np.ndarray) -> np.ndarray:
    return _unit(v - (v @ axis) * axis)


@dataclass
class Side:
    hip_flexion: float = 0.0
    hip_abduction: float = 0.0
    knee_flexion: float = 0.0
    ankle_dorsiflexion: float = 0.0
    shoulder_flexion: float = 0.0
    shoulder_abduction: float = 0.0
    elbow_flexion: float = 0.0


@dataclass
class Pose:
    """Joint angles in degrees (the `joint_angles` columns without the side prefix)."""

    trunk_flexion: float = 0.0
    trunk_lateral_lean: float = 0.0
    trunk_rotation: float = 0.0
    pelvis_obliquity: float = 0.0
    left: Side = field(default_factory=Side)
    right: Side = field(default_factory=Side)

    def expected(self) -> dict[str, float]:
        """Column name -> value `joint_angles` must give."""
        t = self.trunk_direction()
        out = {"trunk_flexion_deg": self.trunk_flexion,
               "trunk_lateral_lean_deg": self.trunk_lateral_lean,
               "trunk_inclination_deg": float(np.degrees(np.arccos(t @ UP))),
               "trunk_rotation_deg": self.trunk_rotation,
               "pelvis_obliquity_deg": self.pelvis_obliquity}
        for name in ("left", "right"):
            side = getattr(self, name)
            for k, v in vars(side).items():
                out[f"{name}_{k}_deg"] = v
        return out

    def trunk_direction(self) -> np.ndarray:
        f, lat = _rad(self.trunk_flexion), _rad(self.trunk_lateral_lean)
        return (np.cos(lat) * (np.sin(f) * HEADING_ANTERIOR + np.cos(f) * UP)
                + np.sin(lat) * HEADING_RIGHT)


def _cardan(flexion: float, abduction: float, frame, lateral: np.ndarray) -> np.ndarray:
    anterior, superior = frame
    f, a = _rad(flexion), _rad(abduction)
    return np.cos(a) * (np.sin(f) * anterior - np.cos(f) * superior) + np.sin(a) * lateral


def _turn(v: np.ndarray, lateral: np.ndarray, deg: float) -> np.ndarray:
    """``v`` rotated by ``deg`` about the part of ``lateral`` perpendicular to it (Rodrigues);
    the angle between the two is then exactly ``deg``."""
    n = _perp(lateral, v)
    b = _rad(deg)
    return np.cos(b) * v + np.sin(b) * np.cross(n, v)


def build(pose: Pose, origin=(0.0, 0.0, 0.9)) -> np.ndarray:
    """Landmarks (33, 3) of ``pose``; landmarks no angle uses stay NaN."""
    L = Landmark
    p = np.full((N_LANDMARKS, 3), np.nan)
    mid_hip = np.asarray(origin, dtype=float)
    w = _rad(pose.pelvis_obliquity)
    r = np.cos(w) * HEADING_RIGHT + np.sin(w) * UP
    t = pose.trunk_direction()
    s = _perp(t, r)
    a = np.cross(s, r)
    rho = _rad(pose.trunk_rotation)
    r_sh = np.cos(rho) * HEADING_RIGHT + np.sin(rho) * HEADING_ANTERIOR
    s_t = _perp(t, r_sh)
    a_t = np.cross(s_t, r_sh)
    mid_sho = mid_hip + 0.5 * t
    for name, sign in (("LEFT", -1.0), ("RIGHT", 1.0)):
        side: Side = getattr(pose, name.lower())
        hip = mid_hip + sign * 0.1 * r
        shoulder = mid_sho + sign * 0.18 * r_sh
        thigh = _cardan(side.hip_flexion, side.hip_abduction, (a, s), sign * r)
        knee = hip + 0.44 * thigh
        shank = _turn(thigh, r, -side.knee_flexion)
        ankle = knee + 0.42 * shank
        up_shank = -shank
        foot = _turn(up_shank, r, side.ankle_dorsiflexion - 90.0)
        heel = ankle - 0.05 * foot - 0.03 * up_shank
        upper = _cardan(side.shoulder_flexion, side.shoulder_abduction, (a_t, s_t),
                        sign * r_sh)
        elbow = shoulder + 0.3 * upper
        wrist = elbow + 0.25 * _turn(upper, r_sh, side.elbow_flexion)
        for lm, v in (("HIP", hip), ("KNEE", knee), ("ANKLE", ankle), ("HEEL", heel),
                      ("FOOT_INDEX", heel + 0.22 * foot), ("SHOULDER", shoulder),
                      ("ELBOW", elbow), ("WRIST", wrist)):
            p[L[f"{name}_{lm}"]] = v
    return p


def rotation(axis: str, deg: float) -> np.ndarray:
    """Rotation matrix about x, y or z."""
    c, s = np.cos(_rad(deg)), np.sin(_rad(deg))
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    m = np.eye(3)
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


#: A few poses with every angle defined, for sessions built of them.
POSES_FOR_SESSIONS = (
    Pose(),
    Pose(trunk_flexion=12, trunk_rotation=8, pelvis_obliquity=2,
         left=Side(hip_flexion=35, knee_flexion=60, ankle_dorsiflexion=-10,
                   shoulder_flexion=-15, elbow_flexion=25),
         right=Side(hip_flexion=-10, hip_abduction=4, knee_flexion=5, ankle_dorsiflexion=8,
                    shoulder_flexion=20, shoulder_abduction=10, elbow_flexion=35)),
    Pose(trunk_flexion=20, trunk_lateral_lean=3,
         left=Side(hip_flexion=90, knee_flexion=90),
         right=Side(hip_flexion=88, knee_flexion=85, elbow_flexion=60)),
)
