"""The labelled real recordings in ``../shared/data`` as (poses, times, reference labels)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np
import numpy.typing as npt

from classifier.labelfile import read_reference_labels
from iaso.kinect import KINECT_UP_AXIS, load_kinect_trials
from iaso.session import WORLD_LANDMARKS_UP_AXIS

OFFICE_DIR = "sitstand_office"
KINECT_NPZ = "tug_kinect_dev/tug_kinect_dev.npz"
#: Kinect TUG phase -> reference label (1 sit-to-stand and 5 turn-and-sit are transitions).
KINECT_PHASES = ("sitting", "transition", "standing", "standing", "standing", "transition")


class VideoLandmarks(Protocol):
    """What `office_recording` reads of MediaPipe's output for a video."""

    world: npt.NDArray[np.float64]
    times_s: npt.NDArray[np.float64]


@dataclass
class Recording:
    """``points`` (N, 33, 3), ``t_s`` (N,), ``truth`` (N,) reference labels."""

    name: str
    points: npt.NDArray[np.float64]
    t_s: npt.NDArray[np.float64]
    truth: npt.NDArray[np.str_]
    up_axis: str
    fps: float


def kinect_recordings(shared_data: Path) -> list[Recording]:
    """The 35 Kinect TUG trials, reference labels from their phases."""
    out = []
    for tr in load_kinect_trials(Path(shared_data) / KINECT_NPZ):
        truth = np.array([KINECT_PHASES[k] for k in tr.labels], dtype="<U10")
        t = np.arange(len(truth)) / tr.fps
        out.append(Recording(f"kinect_{tr.index:02d}", tr.points, t, truth, KINECT_UP_AXIS,
                             tr.fps))
    return out


def office_video(shared_data: Path) -> Path:
    """The office sit/stand video (one camera)."""
    return Path(shared_data) / OFFICE_DIR / "cam0.mp4"


def office_recording(shared_data: Path, landmarks: VideoLandmarks,
                     fps: float = 20.0) -> Recording:
    """The office sit/stand video's MediaPipe world landmarks with its reference labels.

    landmarks : MediaPipe's output for `office_video` (``capture.pose.estimate_video``),
        ``world`` of shape (N, 33, 3) (up axis ``-y``) and ``times_s`` of shape (N,).
    """
    ref = read_reference_labels(Path(shared_data) / OFFICE_DIR / "labels.csv")
    truth = np.array([ref.get(i, "") for i in range(len(landmarks.world))], dtype="<U10")
    return Recording("office", landmarks.world, landmarks.times_s, truth,
                     WORLD_LANDMARKS_UP_AXIS, fps)
