"""Synthetic rigs with known answers, shared by the geometry tests."""

from __future__ import annotations

import cv2
import numpy as np

from iaso.rig import Camera, Rig


def look_at(position, target, up=(0.0, 0.0, 1.0)) -> tuple[np.ndarray, np.ndarray]:
    """Rodrigues rotation and translation (world -> camera) of a camera at ``position``
    looking at ``target`` with image-up along ``up``."""
    position, target, up = (np.asarray(v, dtype=float) for v in (position, target, up))
    z = target - position
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.stack([x, y, z])
    return cv2.Rodrigues(R)[0].ravel(), -R @ position


def ring_rig(n: int = 4, radius_m: float = 3.0, height_m: float = 1.5,
             distortion: bool = True) -> Rig:
    """``n`` 1280x720 cameras on a circle around the origin, looking at (0, 0, 1)."""
    cams = []
    for i in range(n):
        a = 2 * np.pi * i / n + 0.3
        pos = (radius_m * np.cos(a), radius_m * np.sin(a), height_m)
        r, t = look_at(pos, (0.0, 0.0, 1.0))
        f = 900.0 + 20 * i
        K = np.array([[f, 0, 640 + 5 * i], [0, f + 5, 360 - 3 * i], [0, 0, 1]])
        d = np.array([-0.1, 0.05, 0.001, -0.001, 0.0]) if distortion else np.zeros(5)
        cams.append(Camera(f"cam{i}", (1280, 720), K, d, r, t))
    return Rig(cams, world_frame="synthetic", up_axis="+z")


def random_points(n: int, seed: int = 0) -> np.ndarray:
    """(n, 3) points in a 1 m box around (0, 0, 1)."""
    rng = np.random.default_rng(seed)
    return rng.uniform(-0.5, 0.5, size=(n, 3)) + np.array([0.0, 0.0, 1.0])
