"""Synthetic 3D skeletons with known joint angles (z up, metres, facing +x)."""

from __future__ import annotations

import numpy as np

from iaso.skeleton import N_LANDMARKS, Landmark

L = Landmark
THIGH_M, SHANK_M, TRUNK_M = 0.44, 0.42, 0.52
HALF_HIP_M = 0.12


def _unit(deg_from_axis: float, axis_sign: float) -> np.ndarray:
    """Unit vector in the x-z plane, ``deg_from_axis`` from +z (sign +1) or -z (sign -1),
    tilted towards +x."""
    a = np.radians(deg_from_axis)
    return np.array([np.sin(a), 0.0, axis_sign * np.cos(a)])


def pose(thigh_deg: float, shank_deg: float, trunk_deg: float,
         origin=(0.0, 0.0, 0.0)) -> np.ndarray:
    """A skeleton of shape (33, 3).

    ``thigh_deg``/``shank_deg``: thigh and shank inclination from straight down, towards the
    front; ``trunk_deg``: trunk lean from vertical, forwards. Then knee flexion is
    ``thigh_deg - shank_deg``, hip flexion ``thigh_deg + trunk_deg``, pelvis height
    ``(THIGH_M cos thigh + SHANK_M cos shank) / (THIGH_M + SHANK_M)``.
    """
    p = np.full((N_LANDMARKS, 3), np.nan)
    thigh, shank, trunk = _unit(thigh_deg, -1), _unit(shank_deg, -1), _unit(trunk_deg, 1)
    hip_z = THIGH_M * np.cos(np.radians(thigh_deg)) + SHANK_M * np.cos(np.radians(shank_deg))
    for side, y in (("LEFT", HALF_HIP_M), ("RIGHT", -HALF_HIP_M)):
        hip = np.array([0.0, y, hip_z + 0.08])
        knee = hip + THIGH_M * thigh
        ankle = knee + SHANK_M * shank
        shoulder = hip + TRUNK_M * trunk  # shoulders as wide as hips: side planes sagittal
        p[L[f"{side}_HIP"]], p[L[f"{side}_KNEE"]], p[L[f"{side}_ANKLE"]] = hip, knee, ankle
        p[L[f"{side}_SHOULDER"]] = shoulder
        p[L[f"{side}_HEEL"]] = ankle + np.array([-0.05, 0, -0.06])
        p[L[f"{side}_FOOT_INDEX"]] = ankle + np.array([0.15, 0, -0.07])
        p[L[f"{side}_ELBOW"]] = shoulder + np.array([0, 0, -0.28])
        p[L[f"{side}_WRIST"]] = shoulder + np.array([0, 0, -0.52])
        p[L[f"{side}_EAR"]] = shoulder + TRUNK_M * 0.45 * trunk - [0, np.sign(y) * 0.1, 0]
    p[L.NOSE] = (p[L.LEFT_EAR] + p[L.RIGHT_EAR]) / 2 + [0.1, 0, 0]
    return p + np.asarray(origin, dtype=float)


def standing(**kw) -> np.ndarray:
    return pose(2.0, 1.0, 3.0, **kw)


def sitting(**kw) -> np.ndarray:
    return pose(88.0, 8.0, 8.0, **kw)


def rotation_z(deg: float) -> np.ndarray:
    a = np.radians(deg)
    return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])


#: Maps z up to -y up (MediaPipe world frame): rotation of +90 degrees about x.
Z_UP_TO_MINUS_Y = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])


def sequence(segments: list[tuple[str, float]], fps: float = 30.0,
             move_s: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Poses (N, 33, 3), times (N,) and reference labels (N,) of a sitting/standing
    sequence; between unlike segments the pose moves over ``move_s`` (labelled
    ``transition``), interpolating the angles."""
    angles = {"standing": (2.0, 1.0, 3.0), "sitting": (88.0, 8.0, 8.0)}
    frames, truth = [], []
    prev = None
    for label, dur in segments:
        if prev is not None and prev != label:
            n = round(move_s * fps)
            a0, a1 = np.array(angles[prev]), np.array(angles[label])
            for i in range(n):
                u = (1 - np.cos(np.pi * (i + 0.5) / n)) / 2
                frames.append(pose(*(a0 + u * (a1 - a0))))
                truth.append("transition")
        for _ in range(round(dur * fps)):
            frames.append(pose(*angles[label]))
            truth.append(label)
        prev = label
    return np.array(frames), np.arange(len(frames)) / fps, np.array(truth)
