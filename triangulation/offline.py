"""Offline processing of a whole take (``iaso process``): robust triangulation, tied
left/right decisions relabelled by the take's continuity (`triangulation.continuity`), spikes
dropped (points far from their running median, joints that stretch a limb bone), a
spatio-temporal refinement against the views kept (`triangulation.refine`: reprojection,
smooth motion, steady limb lengths), short gaps filled, zero-phase Butterworth smoothing.
The raw result is kept alongside.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from iaso.errors import UsageError
from iaso.rig import Rig
from triangulation.bones import reject_bone_outliers
from triangulation.continuity import relabel_by_continuity
from triangulation.filters import butterworth_zero_phase
from triangulation.gaps import fill_gaps, reject_spikes
from triangulation.refine import RefineSettings, refine_in_windows
from triangulation.robust import RobustResult, RobustSettings, triangulate_robust
from triangulation.swaps import apply_swaps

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
    relabel_window : running-median length (frames, odd) against which tied left/right
        decisions are relabelled (`triangulation.continuity`); None keeps the per-frame ones.
    refine : settings of the spatio-temporal refinement (`triangulation.refine`) run on the
        kept points before gap filling; None skips it.
    """

    robust: RobustSettings = field(default_factory=RobustSettings)
    spike_window: int = 9
    max_spike_m: float | None = 0.05
    bone_tolerance: float | None = 0.15
    max_gap_s: float = 0.2
    cutoff_hz: float | None = 6.0
    order: int = 2
    relabel_window: int | None = 21
    refine: RefineSettings | None = field(default_factory=RefineSettings)

    def __post_init__(self) -> None:
        if not self.max_gap_s >= 0:
            raise UsageError(f"max_gap_s must be >= 0, got {self.max_gap_s}")
        if self.relabel_window is not None and (self.relabel_window < 3
                                                 or self.relabel_window % 2 == 0):
            raise UsageError(f"relabel_window must be an odd number >= 3, got "
                             f"{self.relabel_window}")
        if self.cutoff_hz is not None and not self.cutoff_hz > 0:
            raise UsageError(f"cutoff_hz must be positive, got {self.cutoff_hz}")


@dataclass(frozen=True)
class OfflineResult:
    """What `process_offline` returns.

    raw : RobustResult
        Per-frame robust triangulation (points (F, 33, 3), err_px, ncams, ...), with tied
        left/right decisions relabelled by continuity (same points, labels exchanged).
    points : ndarray of shape (F, 33, 3)
        Gap-filled and smoothed points (metres); NaN in long gaps.
    gap_filled : ndarray of shape (F, 33), bool
        Landmarks that were interpolated (missing in ``raw`` or rejected as spikes;
        single-view fills inside a short gap are replaced by interpolation too, but are not
        marked here: ``raw.single_view`` has them).
    spikes : ndarray of shape (F, 33), bool
        Raw landmarks dropped as spikes or as the cause of a stretched bone.
    relabelled : ndarray of shape (G, F), bool, optional
        Per `triangulation.swaps.SWAP_GROUPS` part and frame, labels mirrored by continuity.
    """

    raw: RobustResult
    points: FloatArray
    gap_filled: npt.NDArray[np.bool_]
    spikes: npt.NDArray[np.bool_]
    relabelled: npt.NDArray[np.bool_] | None = None


def reject_outliers(points: FloatArray, fps: float, settings: OfflineSettings | None = None,
                    single_view: npt.NDArray[np.bool_] | None = None,
                    ) -> tuple[FloatArray, npt.NDArray[np.bool_]]:
    """Prefer interpolation to single-view fills, drop spikes and bone-stretching joints.

    points : ndarray of shape (F, 33, 3); single_view : ndarray of shape (F, 33), optional
    -> (points (F, 33, 3) with rejected samples NaN, spikes (F, 33)).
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
    return kept, spikes


def fill_and_smooth(kept: FloatArray, fps: float, settings: OfflineSettings | None = None,
                    ) -> tuple[FloatArray, npt.NDArray[np.bool_]]:
    """Fill short gaps and smooth: kept (F, 33, 3) -> (points (F, 33, 3), gap_filled (F, 33))."""
    s = settings or OfflineSettings()
    filled = fill_gaps(kept, fps, s.max_gap_s)
    gap = ~np.isfinite(kept).all(-1) & np.isfinite(filled).all(-1)
    return _smooth(filled, fps, s), gap


def _smooth(points: FloatArray, fps: float, s: OfflineSettings) -> FloatArray:
    if s.cutoff_hz is None:
        return points
    return butterworth_zero_phase(points, fps, min(s.cutoff_hz, 0.45 * fps), s.order)


def smooth_offline(points: FloatArray, fps: float, settings: OfflineSettings | None = None,
                   single_view: npt.NDArray[np.bool_] | None = None,
                   ) -> tuple[FloatArray, npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
    """Points without camera views (no refinement): `reject_outliers` then `fill_and_smooth`.

    points : ndarray of shape (F, 33, 3); single_view : ndarray of shape (F, 33), optional
    -> (points (F, 33, 3), gap_filled (F, 33), spikes (F, 33)).
    """
    kept, spikes = reject_outliers(points, fps, settings, single_view)
    filled, gap = fill_and_smooth(kept, fps, settings)
    return filled, gap, spikes


def refine_take(rig: Rig, keypoints: FloatArray, raw: RobustResult, points: FloatArray,
                fps: float, settings: RefineSettings | None = None) -> FloatArray:
    """`triangulation.refine.refine_points` of ``points`` (F, 33, 3) against the views of
    ``raw`` (swap-corrected keypoints (C, F, 33, 3)) -> points (F, 33, 3).

    Only landmarks still equal to ``raw.points`` keep their views; interpolated or replaced
    ones are held by smoothness and bone lengths alone. The views are swap-corrected and
    undistorted one window at a time (a long take's keypoints are not copied).
    """
    observed = (points == raw.points).all(-1)
    kp = np.asarray(keypoints, dtype=np.float64)
    swapped = raw.swapped_parts

    def views(a: int, b: int) -> tuple[FloatArray, FloatArray]:
        window = kp[:, a:b]
        if swapped is not None and swapped[:, :, a:b].any():
            window = apply_swaps(window, swapped[:, :, a:b])
        return rig.undistort(window[..., :2]), np.nan_to_num(window[..., 2])

    return refine_in_windows(rig.projections(), np.asarray(points, dtype=np.float64),
                             raw.used & observed[None], views, fps, settings)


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
    return process_triangulated(rig, keypoints, triangulate_robust(rig, keypoints, world,
                                                                   s.robust), fps, s)


def process_triangulated(rig: Rig, keypoints: FloatArray, raw: RobustResult, fps: float,
                         settings: OfflineSettings | None = None) -> OfflineResult:
    """The steps of `process_offline` after its robust triangulation ``raw`` of
    ``keypoints`` (C, F, 33, 3): a caller holding a long take can let the world landmarks
    go in between. ``raw`` is taken over: its arrays are relabelled in place (the result's
    ``raw``)."""
    if not fps > 0:
        raise UsageError(f"fps must be positive, got {fps}")
    s = settings or OfflineSettings()
    relabelled = None
    if s.relabel_window is not None:
        raw, relabelled = relabel_by_continuity(raw, s.relabel_window, in_place=True)
    kept, spikes = reject_outliers(raw.points, fps, s, raw.single_view)
    if s.refine is None:
        points, gap = fill_and_smooth(kept, fps, s)
        return OfflineResult(raw, points, gap, spikes, relabelled)
    filled = fill_gaps(kept, fps, s.max_gap_s)
    gap = ~np.isfinite(kept).all(-1) & np.isfinite(filled).all(-1)
    # after gap filling, so interpolated samples are pulled to the bone lengths too
    points = _smooth(refine_take(rig, keypoints, raw, filled, fps, s.refine), fps, s)
    return OfflineResult(raw, points, gap, spikes, relabelled)
