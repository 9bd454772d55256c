"""What one camera and a pose model would make of a body whose 3D landmarks are known:
MediaPipe-like 2D and world landmarks with errors of a measured size (pure numpy, scipy's
Gaussian filter).

A pose model's 2D landmark errs by a few pixels and its world landmark's depth relative to
the hips by several centimetres, and both errors wander over a fraction of a second rather
than change from frame to frame. Measured on the pose2sim demo (each camera's MediaPipe
output, heavy model, against the four cameras triangulated together:
``scripts/evaluate_monocular.py``'s "MediaPipe's own errors" lines): relative depth 7.0-9.2
cm RMS, correlated over 0.17-0.23 s; 2D 3.9-7.2 px median on 1920-pixel-tall frames (0.2-0.4
% of the frame; caliscope's seated man at 6 fps: 5.6-8.6 cm). `pose_model_view` adds such
errors to exact projections, so the single-camera path (`monocular.take`) and what follows
it (``iaso tug``) can be scored on recordings whose truth is known:
``scripts/evaluate_tug.py``'s one-camera family.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from scipy.ndimage import gaussian_filter1d

from iaso.skeleton import Landmark
from monocular.camera import project

FloatArray = npt.NDArray[np.float64]


def wandering(rng: np.random.Generator, shape: tuple[int, ...], sd: float, corr_frames: float
              ) -> FloatArray:
    """Gaussian noise of standard deviation ``sd`` along axis 0, smoothed over
    ``corr_frames`` frames (a Gaussian kernel of that standard deviation; 0: independent
    from frame to frame)."""
    d = rng.normal(0.0, 1.0, shape)
    if corr_frames <= 0:
        return sd * d
    d = gaussian_filter1d(d, corr_frames, axis=0, mode="nearest")
    return d * (sd / d.std())


def pose_model_view(points: npt.ArrayLike, matrix: npt.ArrayLike, *, depth_sd_m: float = 0.0,
                    pixel_sd: float = 0.0, corr_frames: float = 0.0, seed: int = 0
                    ) -> tuple[FloatArray, FloatArray]:
    """A pose model's output for camera-frame points (F, 33, 3) (x right, y down, z along the
    view; NaN where the landmark does not exist).

    Returns keypoints (F, 33, 3): pixels (no lens distortion) and visibility (1 where the
    point exists, 0 and NaN pixels where not); and world landmarks (F, 33, 3): hip-centred,
    camera axes, metres. ``pixel_sd`` (pixels, each image axis) and ``depth_sd_m`` (the
    world landmarks' depth) are the errors' standard deviations, wandering over
    ``corr_frames`` frames (`wandering`).
    """
    rng = np.random.default_rng(seed)
    X = np.asarray(points, dtype=np.float64)
    uv = project(X, matrix) + wandering(rng, (*X.shape[:2], 2), pixel_sd, corr_frames)
    seen = np.isfinite(uv).all(-1)
    kp = np.concatenate([uv, seen[..., None].astype(np.float64)], axis=-1)
    world = X - 0.5 * (X[:, Landmark.LEFT_HIP] + X[:, Landmark.RIGHT_HIP])[:, None]
    world[..., 2] += wandering(rng, X.shape[:2], depth_sd_m, corr_frames)
    return kp, world
