"""The 3D stage of a take without a calibration: camera 0 alone, live, in its room frame.

`SingleCameraFuser` has the `capture.fusion.Fuser` interface the take consumer calls
(``rig``, ``fuse_batch``): each instant's camera-0 landmarks go through
`monocular.live.LiveMonocular` (placement, per-instant skeleton fit, the floor as known so
far) and the same causal One-Euro filter as a calibrated take. ``iaso process`` redoes the
take offline on the whole of it (`monocular.take`).
"""

from __future__ import annotations

import numpy as np

from capture.fusion import Fused, FusedBatch
from capture.pose import PoseResult
from iaso.rig import Rig
from iaso.skeleton import N_LANDMARKS
from monocular.camera import MonoCamera
from monocular.live import LiveMonocular, LiveSettings
from monocular.take import ROOM_UP_AXIS
from triangulation.filters import OneEuroFilter


class SingleCameraFuser:
    """Camera 0's instants in the room frame (module docstring); keeps no history beyond
    the bounded one the live floor fit needs. ``live``: a live take, whose floor fits run
    beside it (`monocular.live.LiveMonocular`'s ``background``)."""

    rig: Rig | None = None

    def __init__(self, camera: MonoCamera, *, smooth: bool = True,
                 settings: LiveSettings | None = None, live: bool = False):
        self.camera = camera
        self.smooth = smooth
        self.live = LiveMonocular(camera, settings, background=live)
        self._filter = OneEuroFilter()

    @property
    def world_frame(self) -> str:
        return self.live.world_frame

    @property
    def up_axis(self) -> str:
        return ROOM_UP_AXIS

    def fuse_batch(self, times_s: list[float], poses: list[dict[int, PoseResult]]
                   ) -> FusedBatch:
        """3D of consecutive instants from camera 0's view in each (the others unused)."""
        raw = []
        for t, instant in zip(times_s, poses, strict=True):
            p = instant.get(0)
            pts = self.live.update(t, p.keypoints, p.world) if p is not None else \
                np.full((N_LANDMARKS, 3), np.nan)
            ncams = np.isfinite(pts).all(axis=1).astype(np.int64)
            raw.append(Fused(pts, np.full(N_LANDMARKS, np.nan), ncams))
        final = [Fused(self._filter(t, r.points), r.err_px, r.ncams) for t, r in
                 zip(times_s, raw, strict=True)] if self.smooth else raw
        return FusedBatch(final, raw, None)

    def quality(self) -> dict:
        """``session.json``'s ``quality.monocular`` of the live take (the consumer merges
        it into the take's quality)."""
        return {"monocular": self.live.summary()}
