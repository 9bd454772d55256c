"""MediaPipe world landmarks of a video file, as single-camera ``iaso record`` stores them.

Uses the capture pipeline's decoding and MediaPipe Pose (`capture.pose.estimate_video`), for
the scripts that build and evaluate the shipped model.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import numpy.typing as npt

#: Up axis of MediaPipe world landmarks (y points down in the image).
WORLD_UP_AXIS = "-y"


def world_landmarks(path: str | os.PathLike[str], pose_model: str = "full",
                    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Run the pipeline's MediaPipe Pose (landmark model ``pose_model``) on every frame of a
    video.

    Returns
    -------
    points : ndarray of shape (N, 33, 3)
        World landmarks in metres (origin between the hips, up axis ``-y``); NaN rows where
        no person was found.
    t_s : ndarray of shape (N,)
        Frame times from the video's time stamps, starting at 0.
    """
    from capture.pose import PoseSettings, estimate_video

    got = estimate_video(Path(path), PoseSettings(model=pose_model))
    return got.world, got.times_s
