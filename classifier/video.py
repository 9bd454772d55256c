"""MediaPipe world landmarks of a video file, as the single-camera pipeline records them.

Used by the scripts that build and evaluate the shipped model until ``capture`` offers the
same through its pose module.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import numpy.typing as npt

from iaso.errors import InputFileError
from iaso.skeleton import N_LANDMARKS

#: Up axis of MediaPipe world landmarks (y points down in the image).
WORLD_UP_AXIS = "-y"


def world_landmarks(path: str | os.PathLike[str]) -> tuple[npt.NDArray[np.float64],
                                                           npt.NDArray[np.float64]]:
    """Run MediaPipe Pose (model_complexity=1, video mode) on every frame of a video.

    Returns
    -------
    points : ndarray of shape (N, 33, 3)
        World landmarks in metres (origin between the hips, up axis ``-y``); NaN rows where
        no person was found.
    t_s : ndarray of shape (N,)
        Frame times from the video's time stamps, starting at 0.
    """
    import av
    import mediapipe as mp

    path = Path(path)
    if not path.is_file():
        raise InputFileError(f"{path}: no such video")
    points, times = [], []
    try:
        with mp.solutions.pose.Pose(model_complexity=1) as pose, av.open(str(path)) as box:
            for frame in box.decode(video=0):
                result = pose.process(frame.to_ndarray(format="rgb24"))
                times.append(float(frame.time))
                if result.pose_world_landmarks is None:
                    points.append(np.full((N_LANDMARKS, 3), np.nan))
                    continue
                points.append(np.array([[m.x, m.y, m.z]
                                        for m in result.pose_world_landmarks.landmark]))
    except av.error.FFmpegError as err:
        raise InputFileError(f"{path}: cannot decode video ({err})") from err
    t = np.asarray(times)
    return np.asarray(points).reshape(-1, N_LANDMARKS, 3), t - (t[0] if t.size else 0.0)
