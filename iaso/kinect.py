"""Kinect v2 skeletons (25 joints) mapped onto the MediaPipe landmark layout.

Used to read the labelled TST-TUG trials in ``../shared/data/tug_kinect_dev`` (and any other
Kinect v2 recording) as ordinary 3D poses: metres, Kinect camera frame, up axis ``+y``.
MediaPipe landmarks with no Kinect counterpart (eyes, ears, mouth, pinkies, heels) are NaN.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from enum import IntEnum
from pathlib import Path

import numpy as np
import numpy.typing as npt

from iaso.errors import InputFileError
from iaso.skeleton import N_LANDMARKS, Landmark

KINECT_FPS = 30.0
KINECT_UP_AXIS = "+y"


class KinectJoint(IntEnum):
    """Kinect v2 joint order."""

    SPINE_BASE = 0
    SPINE_MID = 1
    NECK = 2
    HEAD = 3
    SHOULDER_LEFT = 4
    ELBOW_LEFT = 5
    WRIST_LEFT = 6
    HAND_LEFT = 7
    SHOULDER_RIGHT = 8
    ELBOW_RIGHT = 9
    WRIST_RIGHT = 10
    HAND_RIGHT = 11
    HIP_LEFT = 12
    KNEE_LEFT = 13
    ANKLE_LEFT = 14
    FOOT_LEFT = 15
    HIP_RIGHT = 16
    KNEE_RIGHT = 17
    ANKLE_RIGHT = 18
    FOOT_RIGHT = 19
    SPINE_SHOULDER = 20
    HAND_TIP_LEFT = 21
    THUMB_LEFT = 22
    HAND_TIP_RIGHT = 23
    THUMB_RIGHT = 24


K = KinectJoint
#: MediaPipe landmark <- Kinect joint. The head centre stands in for the nose.
KINECT_TO_MEDIAPIPE: dict[Landmark, KinectJoint] = {
    Landmark.NOSE: K.HEAD,
    Landmark.LEFT_SHOULDER: K.SHOULDER_LEFT, Landmark.RIGHT_SHOULDER: K.SHOULDER_RIGHT,
    Landmark.LEFT_ELBOW: K.ELBOW_LEFT, Landmark.RIGHT_ELBOW: K.ELBOW_RIGHT,
    Landmark.LEFT_WRIST: K.WRIST_LEFT, Landmark.RIGHT_WRIST: K.WRIST_RIGHT,
    Landmark.LEFT_INDEX: K.HAND_TIP_LEFT, Landmark.RIGHT_INDEX: K.HAND_TIP_RIGHT,
    Landmark.LEFT_THUMB: K.THUMB_LEFT, Landmark.RIGHT_THUMB: K.THUMB_RIGHT,
    Landmark.LEFT_HIP: K.HIP_LEFT, Landmark.RIGHT_HIP: K.HIP_RIGHT,
    Landmark.LEFT_KNEE: K.KNEE_LEFT, Landmark.RIGHT_KNEE: K.KNEE_RIGHT,
    Landmark.LEFT_ANKLE: K.ANKLE_LEFT, Landmark.RIGHT_ANKLE: K.ANKLE_RIGHT,
    Landmark.LEFT_FOOT_INDEX: K.FOOT_LEFT, Landmark.RIGHT_FOOT_INDEX: K.FOOT_RIGHT,
}
del K


def kinect_to_mediapipe(skeleton_mm: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Map Kinect joints to MediaPipe landmarks.

    Parameters
    ----------
    skeleton_mm : array of shape (N, 25, 3)
        Kinect v2 joints in millimetres; all-zero rows mean "not tracked".

    Returns
    -------
    points : ndarray of shape (N, 33, 3)
        Metres; NaN for untracked joints and landmarks Kinect does not have.
    """
    sk = np.asarray(skeleton_mm, dtype=np.float64)
    if sk.ndim != 3 or sk.shape[1:] != (len(KinectJoint), 3):
        raise ValueError(f"skeleton_mm must have shape (N, 25, 3), got {sk.shape}")
    out = np.full((sk.shape[0], N_LANDMARKS, 3), np.nan)
    for lm, kj in KINECT_TO_MEDIAPIPE.items():
        out[:, lm] = sk[:, kj] / 1000.0
    untracked = np.all(np.abs(out) < 1e-9, axis=-1)
    out[untracked] = np.nan
    return out


@dataclass
class KinectTrial:
    """One labelled TUG trial: ``points`` (N, 33, 3) metres, ``labels`` (N,) phase codes 0-5."""

    index: int
    points: npt.NDArray[np.float64]
    labels: npt.NDArray[np.int64]
    fps: float = KINECT_FPS


def load_kinect_trials(path: str | os.PathLike[str]) -> list[KinectTrial]:
    """Read ``tug_kinect_dev.npz`` (``skeleton_mm``, ``labels``, ``frame_count``)."""
    path = Path(path)
    try:
        data = np.load(path)
        sk, labels, counts = data["skeleton_mm"], data["labels"], data["frame_count"]
    except (OSError, ValueError) as err:
        raise InputFileError(f"{path}: cannot read as .npz ({err})") from err
    except KeyError as err:
        raise InputFileError(f"{path}: missing array {err}") from err
    return [
        KinectTrial(i, kinect_to_mediapipe(sk[i, : counts[i]]), labels[i, : counts[i]].astype(int))
        for i in range(sk.shape[0])
    ]
