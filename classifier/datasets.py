"""The labelled real recordings in ``../shared/data`` as (poses, times, reference labels)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from classifier.labelfile import read_reference_labels
from iaso.kinect import KINECT_UP_AXIS, load_kinect_trials

OFFICE_DIR = "sitstand_office"
KINECT_NPZ = "tug_kinect_dev/tug_kinect_dev.npz"
#: Kinect TUG phase -> reference label (1 sit-to-stand and 5 turn-and-sit are transitions).
KINECT_PHASES = ("sitting", "transition", "standing", "standing", "standing", "transition")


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


def office_recording(shared_data: Path, fps: float = 20.0,
                     pose_model: str = "full") -> Recording:
    """The office sit/stand video through MediaPipe world landmarks (runs MediaPipe, with
    the landmark model ``pose_model``)."""
    from classifier.video import WORLD_UP_AXIS, world_landmarks

    folder = Path(shared_data) / OFFICE_DIR
    points, t = world_landmarks(folder / "cam0.mp4", pose_model)
    ref = read_reference_labels(folder / "labels.csv")
    truth = np.array([ref.get(i, "") for i in range(len(points))], dtype="<U10")
    return Recording("office", points, t, truth, WORLD_UP_AXIS, fps)
