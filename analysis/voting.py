"""Refining phase boundaries by votes of the frames around them (pure numpy).

For one boundary, a *voter* is a ridge regression that reads the body signals of
`analysis.channels.CHANNELS` at a few lags around any frame (`LAGS_S`, seconds) and
predicts how far away the boundary is (e.g. "the pelvis is still rising fast and the trunk
is upright: the person will be standing in 0.2 s"). It is trained on every frame within
``radius_s`` of the labelled boundaries, so each trial gives some twenty-five samples,
not one. In a new trial each frame within ``radius_s`` of the rule estimate casts a vote
(its time plus the predicted distance) and the boundary is the median vote: robust to the
few frames whose signals are glitched. The voters are part of the TUG model file
(`analysis.model`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from analysis.channels import CHANNELS
from analysis.errors import ModelFileError

FloatArray = npt.NDArray[np.float64]

#: The boundaries that are voted where the limbs' events count (the model's ``voters``; its
#: ``voters_without_lines``, used where the lines and limbs are noise, vote all six). The
#: start and seated are not: their events (the head's and the arms' onsets; the
#: pelvis, head, trunk and wrists settling) put them nearer the labelled frame than the
#: votes of signals without the arms do. Held out on the dev trials, the votes moved the
#: start from 0.091 to 0.109 s mean error and the seated from 0.126 to 0.147 s (measured
#: with the knees' onset, since left out, in the start and the limits fixed).
VOTED_BOUNDARIES = ("standing", "turn_start", "turn_end", "approach")
#: Lags (seconds) at which each channel is read around the voting frame.
LAGS_S = (-0.5, -1 / 3, -0.2, -0.1, 0.0, 0.1, 0.2, 1 / 3, 0.5)


@dataclass(frozen=True)
class Voter:
    """Ridge regression of the frames to a boundary.

    Attributes
    ----------
    mean, scale : ndarray of shape (len(CHANNELS) * len(LAGS_S),), feature
        standardisation.
    coef : ndarray of shape (len(CHANNELS) * len(LAGS_S),), weights of the standardised
        features; ``intercept_s`` their offset (seconds to the boundary).
    radius_s : seconds either side of the estimate whose frames vote.
    """

    mean: FloatArray
    scale: FloatArray
    coef: FloatArray
    intercept_s: float
    radius_s: float = 0.4


def lagged(chans: FloatArray, frames: npt.NDArray[np.int64], fps: float) -> FloatArray:
    """Features of ``frames``: each channel at each of `LAGS_S` (edges held).

    Parameters
    ----------
    chans : ndarray of shape (N, C), sampled at ``fps``.
    frames : ndarray of shape (M,)
    fps : float

    Returns
    -------
    ndarray of shape (M, C * len(LAGS_S)), lag-major.
    """
    lags = np.round(np.asarray(LAGS_S) * fps).astype(np.int64)
    idx = np.clip(frames[:, None] + lags[None, :], 0, len(chans) - 1)
    return chans[idx].reshape(len(frames), -1)


def _around(frame: int, radius_s: float, fps: float, n: int | None = None
            ) -> npt.NDArray[np.int64]:
    reach = max(1, round(radius_s * fps))
    lo, hi = frame - reach, frame + reach + 1
    if n is not None:
        lo, hi = max(0, lo), min(n, hi)
    return np.arange(lo, hi)


def fit_voter(chans: Sequence[FloatArray], frames: Sequence[int], fps: float,
              radius_s: float = 0.4, ridge: float = 300.0) -> Voter:
    """Voter of one boundary from labelled trials.

    Parameters
    ----------
    chans : per trial, ndarray of shape (N_i, len(CHANNELS)) (`analysis.channels.channels`).
    frames : per trial, the labelled boundary frame.
    fps : frame rate of the trials.
    radius_s : seconds either side of each labelled boundary whose frames are samples.
    ridge : penalty on the standardised weights.
    """
    if not len(chans) or len(chans) != len(frames):
        raise ValueError(f"{len(chans)} trials of signals for {len(frames)} boundary frames")
    xs, ys = [], []
    for c, f in zip(chans, frames, strict=True):
        around = _around(int(f), radius_s, fps)
        xs.append(lagged(c, around, fps))
        ys.append((int(f) - around) / fps)
    x, y = np.concatenate(xs), np.concatenate(ys).astype(float)
    mean, scale = x.mean(axis=0), x.std(axis=0) + 1e-9
    z = (x - mean) / scale
    a = np.column_stack([np.ones(len(z)), z])
    penalty = ridge * np.eye(a.shape[1])
    penalty[0, 0] = 0.0
    w = np.linalg.solve(a.T @ a + penalty, a.T @ y)
    return Voter(mean, scale, w[1:], float(w[0]), radius_s)


def vote(v: Voter, chans: FloatArray, anchor: int, fps: float) -> int:
    """Median vote of the frames within ``v.radius_s`` of ``anchor``, moved at most
    ``v.radius_s / 2`` from it (a model learned on one kind of recording may only correct
    the rules, not overrule them, on another). Near the recording's edges the lagged
    signals are held at the first or last frame, as they were in training.

    Parameters
    ----------
    v : Voter
    chans : ndarray of shape (N, len(CHANNELS)), sampled at ``fps``.
    anchor : int, the current estimate of the boundary.
    fps : float
    """
    frames = _around(anchor, v.radius_s, fps, len(chans))
    if not len(frames):
        return anchor
    z = (lagged(chans, frames, fps) - v.mean) / v.scale
    votes = frames + fps * (v.intercept_s + z @ v.coef)
    cap = max(1, round(v.radius_s * fps / 2))
    return int(np.clip(round(float(np.median(votes))), anchor - cap, anchor + cap))


def vote_all(bounds: dict[str, int | None], chans: FloatArray,
             voters: dict[str, Voter], fps: float) -> dict[str, int | None]:
    """Boundaries replaced by their voters' results, kept in the given order (each at
    least one frame after the previous one found)."""
    out: dict[str, int | None] = {}
    last = -1
    for name, f in bounds.items():
        if f is not None and name in voters:
            f = vote(voters[name], chans, f, fps)
        if f is not None:
            f = max(f, last + 1)
            last = f
        out[name] = f
    return out


def voter_to_dict(v: Voter) -> dict[str, Any]:
    """A voter as JSON-ready numbers."""
    return {"radius_s": v.radius_s, "intercept_s": round(v.intercept_s, 7),
            "mean": np.round(v.mean, 6).tolist(), "scale": np.round(v.scale, 6).tolist(),
            "coef": np.round(v.coef, 7).tolist()}


def voter_from_dict(d: dict[str, Any], where: str, n_channels: int = len(CHANNELS)) -> Voter:
    """A voter from `voter_to_dict` numbers; `ModelFileError` naming ``where`` when they
    do not fit ``n_channels`` channels (`CHANNELS` by default) and `LAGS_S`."""
    size = n_channels * len(LAGS_S)
    try:
        arrs = [np.asarray(d[k], float) for k in ("mean", "scale", "coef")]
        intercept, radius = float(d["intercept_s"]), float(d["radius_s"])
    except (KeyError, TypeError, ValueError) as err:
        raise ModelFileError(f"{where}: not a boundary voter ({err})") from err
    if any(a.shape != (size,) or not np.isfinite(a).all() for a in arrs):
        raise ModelFileError(f"{where}: mean, scale and coef must be {size} finite numbers "
                             f"each ({n_channels} channels x {len(LAGS_S)} lags)")
    if not (np.isfinite(intercept) and np.isfinite(radius) and radius > 0):
        raise ModelFileError(f"{where}: intercept_s must be finite and radius_s positive")
    return Voter(arrs[0], arrs[1], arrs[2], intercept, radius)
