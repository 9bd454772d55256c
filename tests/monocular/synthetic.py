"""A person with known bone lengths walking, turning, sitting down and standing up on a
flat floor (z up, metres), seen by one camera of known pose: the ground truth the
single-camera tests measure against.

The person: a pelvis that moves along a path at a heading, legs swinging in the sagittal
plane (hip and knee flexion known per frame), the lowest foot landmark on the floor. The
camera: at ``height_m`` looking along the room's +x (pitched down, rolled). What MediaPipe
would give: the 2D landmarks (the camera's projection) and the world landmarks (the same
body, hip-centred, in camera-oriented axes), optionally with depth noise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from iaso.rig import Camera
from iaso.skeleton import Landmark
from monocular.simulate import pose_model_view

L = Landmark
THIGH, SHANK, UPPER_ARM, FOREARM = 0.42, 0.40, 0.30, 0.26
HIP_HALF, SHOULDER_HALF, TRUNK = 0.10, 0.19, 0.52
TOE_HEIGHT = 0.02  # the lowest foot landmark's height over the floor


@dataclass(frozen=True)
class Motion:
    """Per frame: pelvis (F, 2) on the floor, heading (F,) radians (0 = facing +x), hip and
    knee flexion (F, 2) degrees (left, right), trunk lean (F,) degrees; fps."""

    pelvis_xy: np.ndarray
    heading: np.ndarray
    hip_deg: np.ndarray
    knee_deg: np.ndarray
    trunk_deg: np.ndarray
    fps: float


def walk(seconds: float = 6.0, fps: float = 30.0, *, start=(3.0, -1.0), end=(6.0, 1.0),
         heading_deg: float | None = None, sit_s: float = 0.0) -> Motion:
    """A straight walk from ``start`` to ``end`` (gait cycle 1.1 s), facing the way it goes
    (or ``heading_deg``), then ``sit_s`` seconds sitting (hips and knees at 90 deg)."""
    n_walk = round(seconds * fps)
    n_sit = round(sit_s * fps)
    s = np.linspace(0.0, 1.0, n_walk)
    xy = np.asarray(start) + s[:, None] * (np.asarray(end) - np.asarray(start))
    direction = np.arctan2(end[1] - start[1], end[0] - start[0])
    head = np.full(n_walk, np.radians(heading_deg) if heading_deg is not None else direction)
    phase = 2 * np.pi * np.arange(n_walk) / fps / 1.1
    hip = np.stack([20 * np.sin(phase), 20 * np.sin(phase + np.pi)], axis=1) + 5
    knee = np.stack([30 * (1 + np.sin(phase - 1.0)), 30 * (1 + np.sin(phase + np.pi - 1.0))],
                    axis=1) + 5
    trunk = np.full(n_walk, 5.0)
    if n_sit:
        xy = np.concatenate([xy, np.repeat(xy[-1:], n_sit, axis=0)])
        head = np.concatenate([head, np.repeat(head[-1:], n_sit)])
        hip = np.concatenate([hip, np.full((n_sit, 2), 90.0)])
        knee = np.concatenate([knee, np.full((n_sit, 2), 90.0)])
        trunk = np.concatenate([trunk, np.full(n_sit, 10.0)])
    return Motion(xy, head, hip, knee, trunk, fps)


def skeleton(m: Motion) -> np.ndarray:
    """The 33 landmarks (F, 33, 3) of a motion, room frame, the lowest foot landmark
    `TOE_HEIGHT` over the floor."""
    F = len(m.heading)
    fwd = np.stack([np.cos(m.heading), np.sin(m.heading), np.zeros(F)], axis=1)
    left = np.stack([-np.sin(m.heading), np.cos(m.heading), np.zeros(F)], axis=1)
    up = np.array([0.0, 0.0, 1.0])
    p = np.full((F, 33, 3), np.nan)
    pelvis = np.zeros((F, 3))
    lean = np.radians(m.trunk_deg)[:, None]
    trunk = up * np.cos(lean) + fwd * np.sin(lean)
    for k, side in enumerate(("LEFT", "RIGHT")):
        sign = 1.0 if side == "LEFT" else -1.0
        hip = pelvis + sign * HIP_HALF * left
        a = np.radians(m.hip_deg[:, k])[:, None]
        b = np.radians(m.hip_deg[:, k] - m.knee_deg[:, k])[:, None]
        knee = hip + THIGH * (-up * np.cos(a) + fwd * np.sin(a))
        ankle = knee + SHANK * (-up * np.cos(b) + fwd * np.sin(b))
        shoulder = pelvis + TRUNK * trunk + sign * SHOULDER_HALF * left
        elbow = shoulder + UPPER_ARM * (-up * 0.98 + fwd * 0.2)
        wrist = elbow + FOREARM * (-up * 0.6 + fwd * 0.8)
        p[:, L[f"{side}_HIP"]], p[:, L[f"{side}_KNEE"]] = hip, knee
        p[:, L[f"{side}_ANKLE"]] = ankle
        p[:, L[f"{side}_HEEL"]] = ankle - 0.06 * fwd - 0.05 * up
        p[:, L[f"{side}_FOOT_INDEX"]] = ankle + 0.16 * fwd - 0.06 * up
        p[:, L[f"{side}_SHOULDER"]], p[:, L[f"{side}_ELBOW"]] = shoulder, elbow
        p[:, L[f"{side}_WRIST"]] = wrist
        for hand, off in (("PINKY", 0.06), ("INDEX", 0.08), ("THUMB", 0.04)):
            p[:, L[f"{side}_{hand}"]] = wrist + off * (0.8 * fwd - 0.6 * up) + sign * 0.02 * left
        p[:, L[f"{side}_EAR"]] = pelvis + (TRUNK + 0.15) * trunk + sign * 0.07 * left
        for eye, off in (("EYE_INNER", 0.015), ("EYE", 0.03), ("EYE_OUTER", 0.045)):
            p[:, L[f"{side}_{eye}"]] = pelvis + (TRUNK + 0.18) * trunk + 0.08 * fwd \
                + sign * off * left
        p[:, L[f"MOUTH_{side}"]] = pelvis + (TRUNK + 0.1) * trunk + 0.08 * fwd \
            + sign * 0.025 * left
    p[:, L.NOSE] = pelvis + (TRUNK + 0.15) * trunk + 0.1 * fwd
    feet = p[:, [L.LEFT_HEEL, L.RIGHT_HEEL, L.LEFT_FOOT_INDEX, L.RIGHT_FOOT_INDEX], 2]
    sitting = m.hip_deg.min(axis=1) > 80
    lift = np.where(sitting, 0.5, TOE_HEIGHT - feet.min(axis=1))  # seat 0.5 m: feet down
    p[:, :, 2] += lift[:, None]
    if sitting.any():  # a seated person's feet rest on the floor too
        low = p[sitting][:, [L.LEFT_HEEL, L.RIGHT_HEEL, L.LEFT_FOOT_INDEX,
                             L.RIGHT_FOOT_INDEX], 2].min(axis=1)
        p[sitting, :, 2] += (TOE_HEIGHT - low)[:, None]
    p[:, :, :2] += np.concatenate([m.pelvis_xy, np.zeros((F, 1))], axis=1)[:, None, :2]
    return p


def camera(height_m: float = 1.2, pitch_deg: float = 12.0, roll_deg: float = 3.0,
           size=(1920, 1080), focal_px: float = 1100.0, name: str = "cam0") -> Camera:
    """A camera at (0, 0, height) looking along +x, pitched down and rolled; world -> camera
    pose in the `iaso.rig.Camera` convention."""
    forward = np.array([1.0, 0.0, 0.0])
    right = np.array([0.0, -1.0, 0.0])
    down = np.cross(forward, right)  # image y
    R = np.stack([right, down, forward])  # rows: camera axes in the world
    tilt = Rotation.from_euler("xz", [pitch_deg, roll_deg], degrees=True).as_matrix()
    R = tilt @ R
    centre = np.array([0.0, 0.0, height_m])
    K = np.array([[focal_px, 0, size[0] / 2], [0, focal_px, size[1] / 2], [0, 0, 1.0]])
    return Camera(name, size, K, rotation=Rotation.from_matrix(R).as_rotvec(),
                  translation=-R @ centre)


def observe(cam: Camera, points: np.ndarray, *, depth_noise_m: float = 0.0,
            pixel_noise: float = 0.0, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """What MediaPipe would give for ``points`` (F, 33, 3) seen by ``cam``: keypoints (F, 33, 3)
    (pixels, visibility 1) and world landmarks (F, 33, 3) (hip-centred, camera axes), with
    Gaussian noise on the world landmarks' depth and on the pixels, frame to frame
    (`monocular.simulate.pose_model_view`)."""
    return pose_model_view(in_camera(cam, points), cam.matrix, depth_sd_m=depth_noise_m,
                           pixel_sd=pixel_noise, seed=seed)


def in_camera(cam: Camera, points: np.ndarray) -> np.ndarray:
    """Room points (..., 3) in ``cam``'s frame."""
    return points @ cam.rotation_matrix.T + cam.translation
