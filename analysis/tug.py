"""One TUG analysis of a recording: checks, signals, segmentation and metrics (pure)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from analysis.errors import NoPersonError, NoTrialError, TooShortError
from analysis.features import TugSignals, compute_signals
from analysis.metrics import TrialMetrics, trial_metrics
from analysis.segmentation import Params, Segmentation, segment, upright_mask
from analysis.signals import HIPS

#: Shortest recording worth analysing: a sit-to-stand alone takes a second or two.
MIN_DURATION_S = 3.0


@dataclass
class TugResult:
    """Everything the outputs need."""

    signals: TugSignals
    segmentation: Segmentation
    metrics: list[TrialMetrics]
    up_axis: str


def check_recording(points: npt.NDArray[np.float64], fps: float, where: str) -> None:
    """Raise `NoPersonError` or `TooShortError` for recordings that cannot hold a TUG."""
    n = len(points)
    person = np.isfinite(points[:, list(HIPS)]).all(axis=-1).any(axis=1) if n else np.zeros(0)
    if n == 0 or not np.any(np.isfinite(points)):
        raise NoPersonError(f"{where}: no person in any of the {n} frames (no landmark filled)")
    if person.sum() < fps:
        raise NoPersonError(
            f"{where}: hips found in only {int(person.sum())} of {n} frames; no person to analyse")
    if n / fps < MIN_DURATION_S:
        raise TooShortError(f"{where}: {n} frames = {n / fps:.1f} s at {fps:g} fps; "
                            f"a TUG recording needs at least {MIN_DURATION_S:g} s")


def analyse(points: npt.NDArray[np.float64], up_axis: str, fps: float, where: str = "input",
            posture: list[str] | None = None, params: Params | None = None) -> TugResult:
    """Analyse a recording.

    Parameters
    ----------
    points : ndarray of shape (N, 33, 3)
        Metres, NaN where missing.
    up_axis : str
        One of ``+x, -x, +y, -y, +z, -z``.
    fps : float
    where : str
        Input name for messages.
    posture : list of str of length N, optional
        The ``posture`` column of the pose3d.csv, when there is one.
    params : Params, optional

    Raises
    ------
    TugInputError
        No person, too short, landmarks missing, upside down, or no trial found.
    """
    points = np.asarray(points, dtype=float)
    check_recording(points, fps, where)
    sig = compute_signals(points, up_axis, fps, where)
    params = params or Params()
    seg = segment(sig, params)
    _check_trials(sig, seg, params, where)
    return TugResult(sig, seg, [trial_metrics(sig, t, posture) for t in seg.trials], up_axis)


def _check_trials(sig: TugSignals, seg: Segmentation, params: Params, where: str) -> None:
    h = sig.height_rel
    if not upright_mask(sig, params).any():
        raise NoTrialError(
            f"{where}: the person never stands up (pelvis at most {np.nanmax(h):.0%} of the "
            f"standing height {sig.leg_length_m + 0.07:.2f} m, over {len(sig)} frames)")
    if not any(t.bout.rest_before.stop > t.bout.rest_before.start for t in seg.trials):
        raise NoTrialError(
            f"{where}: no sitting at the start: the person is upright from the first frame "
            f"(pelvis at {h[0]:.0%} of standing height) and never sits down before standing "
            "up; a TUG starts seated")
