"""A synthetic standing person seen by a synthetic rig: known 3D points, exact 2D views."""

from __future__ import annotations

import numpy as np

from iaso.rig import Rig
from iaso.skeleton import Landmark

#: Right-side (person's right = +x when facing +y, z up) template, metres; left mirrors x.
_TEMPLATE = {
    "NOSE": (0.0, 0.10, 1.62), "EYE_INNER": (0.02, 0.08, 1.66), "EYE": (0.035, 0.08, 1.66),
    "EYE_OUTER": (0.05, 0.075, 1.66), "EAR": (0.08, 0.0, 1.63), "MOUTH": (0.025, 0.085, 1.56),
    "SHOULDER": (0.20, 0.0, 1.42), "ELBOW": (0.25, 0.02, 1.12), "WRIST": (0.27, 0.06, 0.86),
    "PINKY": (0.28, 0.07, 0.80), "INDEX": (0.26, 0.09, 0.79), "THUMB": (0.24, 0.09, 0.82),
    "HIP": (0.12, 0.0, 0.95), "KNEE": (0.13, 0.03, 0.52), "ANKLE": (0.13, 0.0, 0.09),
    "HEEL": (0.13, -0.05, 0.04), "FOOT_INDEX": (0.13, 0.16, 0.02),
}


def standing_person() -> np.ndarray:
    """(33, 3) landmarks of a person at the origin facing +y."""
    out = np.zeros((len(Landmark), 3))
    for lm in Landmark:
        key = lm.name.replace("LEFT", "").replace("RIGHT", "").strip("_")
        x, y, z = _TEMPLATE[key]
        out[lm] = (-x if "LEFT" in lm.name else x, y, z)
    return out


def moving_person(n_frames: int, seed: int = 0, jitter_m: float = 0.01) -> np.ndarray:
    """(F, 33, 3): the person walking slowly and turning a little, with small jitter."""
    rng = np.random.default_rng(seed)
    base = standing_person()
    out = np.empty((n_frames, len(Landmark), 3))
    for f in range(n_frames):
        a = 0.3 * np.sin(f / 7.0)
        R = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
        shift = np.array([0.2 * np.sin(f / 11.0), 0.01 * f, 0.0])
        out[f] = base @ R.T + shift + rng.normal(0, jitter_m, size=base.shape)
    return out


def observe(rig: Rig, points: np.ndarray, visibility: float = 0.95) -> np.ndarray:
    """Exact MediaPipe-style keypoints (C, F, 33, 3): projected pixels + visibility."""
    px = rig.project(points)
    vis = np.full((*px.shape[:-1], 1), visibility)
    return np.concatenate([px, vis], axis=-1)


def world_landmarks(rig: Rig, points: np.ndarray) -> np.ndarray:
    """MediaPipe-style world landmarks (C, F, 33, 3): the true skeleton in each camera's
    orientation, origin between the hips."""
    hips = (points[:, Landmark.LEFT_HIP] + points[:, Landmark.RIGHT_HIP]) / 2
    centred = points - hips[:, None]
    return np.stack([centred @ cam.rotation_matrix.T for cam in rig.cameras])
