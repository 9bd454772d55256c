"""From the landmarks of one synchronised instant to one 3D pose.

Calibrated (``mode = "multi"``): undistort + visibility-weighted DLT of the cameras present,
with outlier views rejected and left/right swaps corrected (`triangulation.robust`) and a
causal One-Euro filter for live use. Uncalibrated (``mode = "single"``): MediaPipe's world
landmarks of the first camera, metres, origin between the hips, up axis ``-y``.

Also here: matching the calibration's cameras to the sources, and the frame-size rule.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from capture.pose import PoseResult
from iaso.errors import CalibrationError, UsageError
from iaso.rig import Rig
from iaso.skeleton import N_LANDMARKS
from triangulation.filters import OneEuroFilter
from triangulation.live import LiveTriangulator
from triangulation.robust import RobustResult, RobustSettings

log = logging.getLogger(__name__)
FloatArray = npt.NDArray[np.float64]

#: An H.264 encoder may crop a frame to its display size (e.g. 1088 coded -> 1080 shown):
#: fewer than one 16-px macroblock off at the right/bottom edge keeps pixel coordinates.
MAX_ENCODER_CROP_PX = 15
SINGLE_UP_AXIS = "-y"
SINGLE_WORLD_FRAME = "MediaPipe world landmarks of camera 0 (origin between the hips)"


def match_rig(rig: Rig, names: list[str],
              calibration_cameras: Sequence[str] | None = None) -> Rig:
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
        twice = sorted({w for w in wanted if list(wanted).count(w) > 1})
        if twice:
            raise UsageError(f"--calibration-cameras names {', '.join(twice)} more than once; "
                             "each source is one calibration camera")
    elif twice := sorted({n for n in names if names.count(n) > 1 and n in known}):
        # a/cam01.mp4 and b/cam01.mp4 would both be calibration camera cam01: never guess
        raise UsageError(f"sources {', '.join(twice)} share a name; say which calibration "
                         f"camera each is with --calibration-cameras (it has "
                         f"{', '.join(known)})")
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


@dataclass(frozen=True)
class FusedBatch:
    """What `Fuser.fuse_batch` returns for F consecutive instants.

    final : the 3D recorded and published (One-Euro filtered when smoothing), F entries.
    raw : the 3D before smoothing, F entries (the same objects when not smoothing).
    result : the full triangulation of the F instants (views used, errors, swaps) for the
        take's quality; None for a single-camera take.
    """

    final: list[Fused]
    raw: list[Fused]
    result: RobustResult | None


class Fuser:
    """Per-instant 3D for a live take (stateful: the filter and the previous frame); keeps
    no history."""

    def __init__(self, rig: Rig | None, n_cameras: int, *, min_visibility: float = 0.5,
                 smooth: bool = True):
        self.rig = rig
        self.n = n_cameras
        self.smooth = smooth
        self._filter = OneEuroFilter()
        self._live = None
        if rig is not None:
            self._live = LiveTriangulator(rig, RobustSettings(min_visibility=min_visibility))

    def fuse_batch(self, times_s: list[float], poses: list[dict[int, PoseResult]]) -> FusedBatch:
        """3D of consecutive instants ``poses[f] = {camera: PoseResult}`` at ``times_s``, in
        one batched triangulation (a take read from files fuses several at once: the answers
        are the same as one by one, the per-instant Python work, which competes with the
        pose workers for the interpreter, is a fraction)."""
        if self._live is None:
            raw = [self._world(p) for p in poses]
            final = [Fused(self._filter(t, r.points), r.err_px, r.ncams) for t, r in
                     zip(times_s, raw, strict=True)] if self.smooth else raw
            return FusedBatch(final, raw, None)
        F = len(poses)
        kp = np.full((self.n, F, N_LANDMARKS, 3), np.nan)
        world = np.full((self.n, F, N_LANDMARKS, 3), np.nan)
        for f, instant in enumerate(poses):
            for cam, pose in instant.items():
                kp[cam, f], world[cam, f] = pose.keypoints, pose.world
        result, smoothed = self._live.update_batch(np.asarray(times_s, dtype=np.float64), kp,
                                                   world)
        raw = [Fused(result.points[f], result.err_px[f], result.ncams[f]) for f in range(F)]
        final = [Fused(smoothed[f], r.err_px, r.ncams) for f, r in enumerate(raw)] \
            if self.smooth else raw
        return FusedBatch(final, raw, result)

    @staticmethod
    def _world(poses: dict[int, PoseResult]) -> Fused:
        """Uncalibrated: camera 0's MediaPipe world landmarks."""
        p = poses.get(0)
        pts = p.world.copy() if p is not None else np.full((N_LANDMARKS, 3), np.nan)
        ncams = np.isfinite(pts).all(axis=1).astype(np.int64)
        return Fused(pts, np.full(N_LANDMARKS, np.nan), ncams)
