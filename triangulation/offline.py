"""Offline processing of a whole take (``iaso process``): robust triangulation, spikes
dropped (points far from their running median, joints that stretch a limb bone), short gaps
filled, zero-phase Butterworth smoothing. The raw result is kept alongside.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from calibration.rig import Rig
from iaso.errors import UsageError
from triangulation.bones import reject_bone_outliers
from triangulation.filters import butterworth_zero_phase
from triangulation.gaps import fill_gaps, reject_spikes
from triangulation.robust import RobustResult, RobustSettings, triangulate_robust

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class OfflineSettings:
    """Typed settings of `process_offline`.

    robust : settings of the robust triangulation.
    spike_window : frames of the running median spikes are measured against (odd).
    max_spike_m : points farther than this from that median are dropped (None: keep all).
    bone_tolerance : drop the joint to blame where a limb bone leaves its median length by
        more than this fraction (None: keep all).
    max_gap_s : longest gap to interpolate (seconds); longer gaps stay NaN.
    cutoff_hz : -3 dB frequency of the zero-phase Butterworth; None leaves points unsmoothed.
    order : order of each Butterworth pass.
    """

    robust: RobustSettings = field(default_factory=RobustSettings)
    spike_window: int = 9
    max_spike_m: float | None = 0.05
    bone_tolerance: float | None = 0.15
    max_gap_s: float = 0.2
    cutoff_hz: float | None = 6.0
    order: int = 2

    def __post_init__(self) -> None:
        if not self.max_gap_s >= 0:
            raise UsageError(f"max_gap_s must be >= 0, got {self.max_gap_s}")
        if self.cutoff_hz is not None and not self.cutoff_hz > 0:
            raise UsageError(f"cutoff_hz must be positive, got {self.cutoff_hz}")


@dataclass(frozen=True)
class OfflineResult:
    """What `process_offline` returns.

    raw : RobustResult
        Per-frame robust triangulation (points (F, 33, 3), err_px, ncams, ...).
    points : ndarray of shape (F, 33, 3)
        Gap-filled and smoothed points (metres); NaN in long gaps.
    gap_filled : ndarray of shape (F, 33), bool
        Landmarks that were interpolated (missing in ``raw`` or rejected as spikes;
        single-view fills inside a short gap are replaced by interpolation too, but are not
        marked here: ``raw.single_view`` has them).
    spikes : ndarray of shape (F, 33), bool
        Raw landmarks dropped as spikes or as the cause of a stretched bone.
    """

    raw: RobustResult
    points: FloatArray
    gap_filled: npt.NDArray[np.bool_]
    spikes: npt.NDArray[np.bool_]


def smooth_offline(points: FloatArray, fps: float, settings: OfflineSettings | None = None,
                   single_view: npt.NDArray[np.bool_] | None = None,
                   ) -> tuple[FloatArray, npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
    """Prefer interpolation to single-view fills, drop spikes, fill short gaps, smooth.

    points : ndarray of shape (F, 33, 3); single_view : ndarray of shape (F, 33), optional
    -> (points (F, 33, 3), gap_filled (F, 33), spikes (F, 33)).
    """
    s = settings or OfflineSettings()
    spikes = np.zeros(points.shape[:2], dtype=bool)
    kept = points
    if single_view is not None and single_view.any():
        # a short gap between multi-view samples is better bridged than guessed from one
        # camera's world landmarks (~10 cm off on the pose2sim demo)
        multi = np.where(single_view[..., None], np.nan, points)
        bridged = fill_gaps(multi, fps, s.max_gap_s)
        kept = np.where((single_view & np.isfinite(bridged).all(-1))[..., None], bridged, points)
    if s.max_spike_m is not None and points.shape[0] >= s.spike_window:
        kept, spikes = reject_spikes(points, s.spike_window, s.max_spike_m)
    if s.bone_tolerance is not None and points.shape[0] >= s.spike_window:
        kept, stretched = reject_bone_outliers(kept, s.bone_tolerance, s.spike_window)
        spikes |= stretched
    filled = fill_gaps(kept, fps, s.max_gap_s)
    gap = ~np.isfinite(kept).all(-1) & np.isfinite(filled).all(-1)
    if s.cutoff_hz is not None:
        filled = butterworth_zero_phase(filled, fps, min(s.cutoff_hz, 0.45 * fps), s.order)
    return filled, gap, spikes


def process_offline(rig: Rig, keypoints: FloatArray, world: FloatArray | None, fps: float,
                    settings: OfflineSettings | None = None) -> OfflineResult:
    """Robust triangulation, gap filling and zero-phase smoothing of a whole take.

    Parameters
    ----------
    rig : Rig with C >= 2 cameras.
    keypoints : ndarray of shape (C, F, 33, 3)
        Pixel x, pixel y, visibility; NaN where a camera saw no person.
    world : ndarray of shape (C, F, 33, 3) or None
        MediaPipe world landmarks (to fill joints seen by one camera).
    fps : float
        Frame rate of the synchronised frames.
    settings : OfflineSettings, optional

    Returns
    -------
    OfflineResult
    """
    if not fps > 0:
        raise UsageError(f"fps must be positive, got {fps}")
    s = settings or OfflineSettings()
    raw = triangulate_robust(rig, keypoints, world, s.robust)
    points, gap, spikes = smooth_offline(raw.points, fps, s, raw.single_view)
    return OfflineResult(raw, points, gap, spikes)
