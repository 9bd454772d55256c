"""From the landmarks of one synchronised instant to one 3D pose.

Calibrated (``mode = "multi"``): undistort + visibility-weighted DLT of the cameras present,
with outlier views rejected and left/right swaps corrected (`triangulation.robust`) and a
causal One-Euro filter for live use. Uncalibrated (``mode = "single"``): MediaPipe's world
landmarks of the first camera, metres, origin between the hips, up axis ``-y``.

Also here: matching the calibration's cameras to the sources, and the frame-size rule.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from calibration.rig import Rig
from capture.pose import PoseResult
from iaso.errors import CalibrationError, UsageError
from iaso.skeleton import N_LANDMARKS

log = logging.getLogger(__name__)
FloatArray = npt.NDArray[np.float64]

#: An H.264 encoder may crop a frame to its display size (e.g. 1088 coded -> 1080 shown):
#: fewer than one 16-px macroblock off at the right/bottom edge keeps pixel coordinates.
MAX_ENCODER_CROP_PX = 15
SINGLE_UP_AXIS = "-y"
SINGLE_WORLD_FRAME = "MediaPipe world landmarks of camera 0 (origin between the hips)"


def match_rig(rig: Rig, names: list[str], specs: list[str],
              calibration_cameras: list[str] | None = None) -> Rig:
    """The calibration's cameras in source order.

    By ``calibration_cameras`` when given, else by source name (``cam01.mp4`` -> ``cam01``)
    when every source name is a calibration camera, else by position when the counts agree.
    """
    known = rig.names
    if calibration_cameras:
        wanted = calibration_cameras
        if len(wanted) != len(names):
            raise UsageError(f"--calibration-cameras names {len(wanted)} cameras for "
                             f"{len(names)} sources")
    elif all(n in known for n in names):
        wanted = names
    elif len(known) == len(names):
        return rig
    else:
        raise UsageError(
            f"{len(names)} source(s) but the calibration has {len(known)} cameras "
            f"({', '.join(known)}); name the ones used with --calibration-cameras"
        )
    missing = [w for w in wanted if w not in known]
    if missing:
        raise CalibrationError(f"calibration has no camera named {', '.join(missing)} "
                               f"(it has {', '.join(known)})")
    return rig.subset([known.index(w) for w in wanted])


def check_frame_size(spec: str, frame_size: tuple[int, int], rig: Rig, cam: int) -> None:
    """Refuse frames the calibration does not describe; accept an encoder crop with a warning.

    Same size: fine. Smaller by at most `MAX_ENCODER_CROP_PX` in each direction: the encoder
    cut the right/bottom edge (pixel coordinates keep their meaning), warn. Anything else
    (larger, rescaled, rotated): `CalibrationError` — the intrinsics would be wrong.
    """
    c = rig.cameras[cam]
    (w, h), (cw, ch) = frame_size, c.size
    if (w, h) == (cw, ch):
        return
    if 0 <= cw - w <= MAX_ENCODER_CROP_PX and 0 <= ch - h <= MAX_ENCODER_CROP_PX:
        log.warning("%s: frames are %dx%d but calibration camera %s is %dx%d; assuming the "
                    "encoder cropped the right/bottom edge (coordinates unchanged)",
                    spec, w, h, c.name, cw, ch)
        return
    raise CalibrationError(
        f"{spec}: frames are {w}x{h} but calibration camera {c.name} expects {cw}x{ch}; "
        "record at the calibrated size or calibrate this size"
    )


@dataclass(frozen=True)
class Fused:
    """One instant in 3D: points (33, 3) metres, err_px (33,), ncams (33,)."""

    points: FloatArray
    err_px: FloatArray
    ncams: npt.NDArray[np.int64]


class Fuser:
    """Per-instant 3D for the live pipeline (stateful: the One-Euro filter)."""

    def __init__(self, rig: Rig | None, n_cameras: int, *, min_visibility: float = 0.5,
                 smooth: bool = True):
        self.rig = rig
        self.n = n_cameras
        self.min_visibility = min_visibility
        self._filter = None
        self.swaps = np.zeros(n_cameras, dtype=np.int64)
        if smooth:
            try:
                from triangulation.filters import OneEuroFilter
            except ImportError:  # the filters module is optional at this layer
                OneEuroFilter = None
            if OneEuroFilter is not None:
                self._filter = OneEuroFilter()

    @property
    def mode(self) -> str:
        return "multi" if self.rig is not None else "single"

    def fuse(self, time_s: float, poses: dict[int, PoseResult]) -> tuple[Fused, Fused]:
        """(filtered, raw) 3D of one instant; the two are the same object without a filter."""
        raw = self._single(poses) if self.rig is None else self._multi(poses)
        if self._filter is None:
            return raw, raw
        return Fused(self._filter(time_s, raw.points), raw.err_px, raw.ncams), raw

    def _single(self, poses: dict[int, PoseResult]) -> Fused:
        p = poses.get(0)
        pts = p.world.copy() if p is not None else np.full((N_LANDMARKS, 3), np.nan)
        ncams = np.isfinite(pts).all(axis=1).astype(np.int64)
        return Fused(pts, np.full(N_LANDMARKS, np.nan), ncams)

    def _multi(self, poses: dict[int, PoseResult]) -> Fused:
        kp = np.full((self.n, 1, N_LANDMARKS, 3), np.nan)
        world = np.full((self.n, 1, N_LANDMARKS, 3), np.nan)
        for cam, p in poses.items():
            kp[cam, 0] = p.keypoints
            world[cam, 0] = p.world
        tri = triangulate_instant(self.rig, kp, world, self.min_visibility)
        swapped = getattr(tri, "swapped", None)
        if swapped is not None:
            self.swaps += swapped[:, 0].astype(np.int64)
        return Fused(tri.points[0], tri.err_px[0], tri.ncams[0])


def triangulate_instant(rig: Rig, keypoints: FloatArray, world: FloatArray,
                        min_visibility: float):
    """Robust triangulation when `triangulation.robust` is available, else weighted DLT."""
    try:
        from triangulation.robust import RobustSettings, triangulate_robust
    except ImportError:
        from triangulation.landmarks import triangulate_landmarks

        return triangulate_landmarks(rig, keypoints, min_visibility=min_visibility)
    return triangulate_robust(rig, keypoints, world,
                              RobustSettings(min_visibility=min_visibility))
