"""One TUG analysis of a recording: checks, canonical form, segmentation and metrics (pure).

1. `prepare`: the recording on the model's regular time grid (`analysis.timebase`) and its
   vertical found from the body (`analysis.vertical`; the given up axis is a hint).
2. `analyse`: the canonical copy (`analysis.canonical`: stops set aside, tempo normalised),
   its phases (`analysis.segmentation`; found twice where a movement is played at its own
   tempo, the second time within the phase found for it), carried back to the grid; the
   metrics of each trial on the recording itself (`analysis.metrics`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from analysis.canonical import Canonical, canonicalize, over_phases, phase_windows
from analysis.errors import NoPersonError, NoTrialError, TooShortError
from analysis.events import MAX_LINE_NOISE_DEG, line_noise_deg, lines_reliable
from analysis.features import TugSignals, compute_signals
from analysis.metrics import TrialMetrics, trial_metrics
from analysis.model import TugModel
from analysis.segmentation import Params, Segmentation, segment
from analysis.signals import HIPS, fill_gaps, up_vector
from analysis.timebase import Timebase, nearest_rows, regrid, times_or_rate
from analysis.tracking import mark_untracked, untracked_runs, untracked_warnings
from analysis.vertical import Vertical, body_frame, estimate_vertical

FloatArray = npt.NDArray[np.float64]

#: Shortest recording worth analysing: a sit-to-stand alone takes a second or two.
MIN_DURATION_S = 3.0


#: The vertical of a prepared recording: its points are in the body's own axes.
UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class Prepared:
    """A recording on the model's grid in its own axes: ``points`` (F, 33, 3), metres, in
    the body frame (``rotation`` (3, 3) takes input coordinates to it: z the vertical, x the
    walking direction, see `analysis.vertical.body_frame`), its ``timebase``, the recorded
    row nearest each grid frame (``grid_rows``, (F,)) and its ``vertical`` (in input
    coordinates)."""

    points: FloatArray
    timebase: Timebase
    grid_rows: npt.NDArray[np.int64]
    vertical: Vertical
    rotation: FloatArray

    def to_input(self, v: npt.ArrayLike) -> FloatArray:
        """Vectors or points (..., 3) of the body frame in the input's coordinates."""
        return np.asarray(v, dtype=float) @ self.rotation


@dataclass
class TugResult:
    """Everything the outputs need; frames are grid frames (see ``prepared.timebase``);
    ``untracked`` the stretches without the person (`analysis.tracking`)."""

    signals: TugSignals
    segmentation: Segmentation
    metrics: list[TrialMetrics]
    up_axis: str | None
    prepared: Prepared
    canonical: Canonical
    untracked: list[tuple[int, int]]
    where: str = "input"
    #: How far the shoulder and hip lines lie from across the walkway while walking
    #: (`analysis.events.line_noise_deg`); over `MAX_LINE_NOISE_DEG` they are not used.
    line_noise_deg: float = float("nan")

    @property
    def vertical(self) -> Vertical:
        return self.prepared.vertical

    @property
    def warnings(self) -> list[str]:
        """What a user should know: the vertical's warnings, the untracked stretches and
        line orientations not used."""
        lines = [] if lines_reliable(self.line_noise_deg) else [
            f"{self.where}: while walking, the shoulder and hip lines lie "
            f"{self.line_noise_deg:.0f} deg from across the walkway (at most "
            f"{MAX_LINE_NOISE_DEG:g} expected; one camera's depth orients them poorly): the "
            "turn and the approach to the chair are timed from the walking path alone"]
        return [*self.vertical.warnings,
                *untracked_warnings(self.untracked, self.timebase.fps, self.where,
                                    self.timebase.time_of(0)), *lines]

    @property
    def timebase(self) -> Timebase:
        return self.prepared.timebase


def check_recording(points: FloatArray, time_s: FloatArray, where: str) -> None:
    """Raise `NoPersonError` or `TooShortError` for recordings that cannot hold a TUG."""
    n = len(points)
    if n == 0 or not np.any(np.isfinite(points)):
        raise NoPersonError(f"{where}: no person in any of the {n} frames (no landmark filled)")
    person = np.isfinite(points[:, list(HIPS)]).all(axis=-1).any(axis=1)
    duration = float(time_s[-1] - time_s[0]) if n > 1 else 0.0
    rate = (n - 1) / duration if duration > 0 else 1.0
    if person.sum() < rate:
        raise NoPersonError(
            f"{where}: hips found in only {int(person.sum())} of {n} frames; no person to analyse")
    if duration < MIN_DURATION_S:
        raise TooShortError(f"{where}: {n} frames = {duration:.1f} s; a TUG recording needs at "
                            f"least {MIN_DURATION_S:g} s")


def prepare(points: npt.ArrayLike, time_s: npt.ArrayLike | None, up_axis: str | None,
            fps: float, where: str = "input", rate: float | None = None) -> Prepared:
    """A recording on a regular grid at ``fps``, with its vertical.

    Parameters
    ----------
    points : array of shape (R, 33, 3)
        Recorded rows, metres, NaN where missing.
    time_s : array of shape (R,), optional
        Their capture times; when missing or not increasing, rows are taken at ``rate``.
    up_axis : str, optional
        The up axis the recording claims (``+x, -x, +y, -y, +z, -z``): a hint, checked.
    fps : float
        The grid rate (the model's).
    rate : float, optional
        Frame rate of the rows when ``time_s`` is unusable.
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 3 or p.shape[1:] != (33, 3):
        raise ValueError(f"points must have shape (N, 33, 3), got {p.shape}")
    t = times_or_rate(time_s, len(p), rate)
    check_recording(p, t, where)
    grid, tb = regrid(p, t, fps)
    hint = up_vector(up_axis) if up_axis is not None else None
    filled = fill_gaps(grid)
    vertical = estimate_vertical(filled, fps, hint, where)
    rot = body_frame(filled, vertical.up)
    return Prepared(grid @ rot.T, tb, nearest_rows(t, tb), vertical, rot)


def analyse(points: npt.ArrayLike, time_s: npt.ArrayLike | None, up_axis: str | None,
            model: TugModel, where: str = "input", posture: list[str] | None = None,
            params: Params | None = None, rate: float | None = None) -> TugResult:
    """Analyse a recording.

    Parameters
    ----------
    points : array of shape (R, 33, 3)
        Metres, NaN where missing.
    time_s : array of shape (R,), optional
        Capture time of each row (rows may be missing: dropped frames).
    up_axis : str, optional
        The up axis the recording claims; a hint (the vertical is found from the body).
    model : TugModel
        The learned part (`TugModel.load`).
    where : str
        Input name for messages.
    posture : list of str of length R, optional
        The ``posture`` column of the pose3d.csv, when there is one.
    params : Params, optional
    rate : float, optional
        Frame rate of the rows when ``time_s`` is unusable.

    Raises
    ------
    TugInputError
        No person, too short, landmarks missing, hip-centred, or no trial found.
    """
    prep = prepare(points, time_s, up_axis, model.fps, where, rate)
    params = params or Params()
    canon, sig = canonicalize(prep.points, UP, model, where, params)
    lines, seg_c = _segmented(canon, model, params, where)
    phases = phase_windows(canon, seg_c)
    if phases:  # a movement of its own tempo: again, over the phase found for it
        canon = over_phases(prep.points, canon, phases, model)
        lines, seg_c = _segmented(canon, model, params, where)
    untracked = untracked_runs(prep.points, model.fps)
    seg = mark_untracked(canon.to_grid(seg_c, sig), untracked, model.fps,
                         prep.timebase.time_of(0))
    _check_trials(sig, seg, where)
    grid_posture = None if posture is None else [posture[r] for r in prep.grid_rows]
    metrics = [trial_metrics(sig, t, grid_posture) for t in seg.trials]
    return TugResult(sig, seg, metrics, up_axis, prep, canon, untracked, where, lines)


def _segmented(canon: Canonical, model: TugModel, params: Params, where: str
               ) -> tuple[float, Segmentation]:
    """The canonical copy's shoulder and hip lines' noise (`line_noise_deg`) and its
    segmentation."""
    sig_c = compute_signals(canon.points, UP, model.fps, where, canon.jitter_m)
    lines = line_noise_deg(sig_c)
    return lines, segment(sig_c, model, params, canon.stops, canon.tempo, lines_reliable(lines))


def _check_trials(sig: TugSignals, seg: Segmentation, where: str) -> None:
    h = sig.height_rel
    if not seg.trials:
        raise NoTrialError(
            f"{where}: the person never stands up (pelvis at most {np.nanmax(h):.0%} of the "
            f"standing height {sig.leg_length_m + 0.07:.2f} m, over {len(sig)} frames)")
