"""What the two demo-recording test modules (full and heavy pose model) both measure on the
pose2sim take: the cam01+cam02 vs four-camera distance, the rig refined on each half, and
the live output's lag behind the offline result."""

from __future__ import annotations

import numpy as np

from triangulation.live import LiveTriangulator
from triangulation.offline import process_offline
from triangulation.quality import lag_frames

FPS = 60.0
FIRST, SECOND = slice(0, 50), slice(50, 100)  # the halves of the take


def pair_distance(four, two, frames=slice(None)):
    """Per frame and landmark, the distance (m) of the two processed results."""
    return np.linalg.norm(four.points[frames] - two.points[frames], axis=-1)


def refined_per_half(rig, kp, wl) -> dict:
    """The rig refined (`calibration.refine`) on each half of the frames, and the whole take
    processed with it: {first frame of the half: (rig, all four, cam01+cam02)}."""
    from calibration.refine import refine_rig

    out = {}
    for half in (FIRST, SECOND):
        r = refine_rig(rig, kp[:, half]).rig
        out[half.start] = (r, process_offline(r, kp, wl, FPS),
                           process_offline(r.subset([0, 1]), kp[:2], wl[:2], FPS))
    return out


def live_lags(rig, kp, wl, offline_points):
    """Lags (frames) of the live One-Euro output behind ``offline_points``, per moving
    trajectory (`triangulation.quality.lag_frames`)."""
    live = LiveTriangulator(rig)
    pts = np.stack([live.update(f / FPS, kp[:, f], wl[:, f]).points
                    for f in range(kp.shape[1])])
    return lag_frames(pts, offline_points)
