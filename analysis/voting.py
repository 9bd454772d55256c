"""Refining phase boundaries by votes of the frames around them (pure numpy).

For one boundary, a *voter* is a ridge regression that reads the body signals of
`analysis.alignment.CHANNELS` at a few lags around any frame and predicts how many frames
away the boundary is (e.g. "the pelvis is still rising fast and the trunk is upright: the
person will be standing in 6 frames"). It is trained on every frame within
+-``radius`` frames of the labelled boundaries, so each trial gives some fifty samples,
not one. In a new trial each frame within ``radius`` of the rule estimate casts a vote
(its frame plus the predicted distance) and the boundary is the median vote: robust to
the few frames whose signals are glitched. The weights are a short list of numbers per
boundary and signal (shipped in ``analysis/tug_voters.json``).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import numpy.typing as npt

from analysis.alignment import CHANNELS, frames_around
from analysis.errors import ModelFileError

FloatArray = npt.NDArray[np.float64]

#: Lags (frames) at which each channel is read around the voting frame.
LAGS = (-15, -10, -6, -3, 0, 3, 6, 10, 15)
#: Shipped voters.
VOTERS_PATH = Path(__file__).with_name("tug_voters.json")


@dataclass(frozen=True)
class Voter:
    """Ridge regression of the frames to a boundary.

    Attributes
    ----------
    mean, scale : ndarray of shape (len(CHANNELS) * len(LAGS),), feature standardisation.
    coef : ndarray of shape (len(CHANNELS) * len(LAGS),), weights of the standardised
        features; ``intercept`` their offset (frames).
    radius : int, frames either side of the estimate that vote.
    fps : float, frame rate of the training trials (frames above are at this rate; other
        rates are scaled).
    weight : float, 0-1, share of the vote in the boundary (the rest: the rule estimate).
    """

    mean: FloatArray
    scale: FloatArray
    coef: FloatArray
    intercept: float
    radius: int
    fps: float = 30.0
    weight: float = 1.0


def lagged(chans: FloatArray, frames: npt.NDArray[np.int64], rate: float = 1.0
           ) -> FloatArray:
    """Features of ``frames``: each channel at each of `LAGS` (edges held).

    Parameters
    ----------
    chans : ndarray of shape (N, C)
    frames : ndarray of shape (M,)
    rate : float
        Frames of ``chans`` per frame of the lags (recording fps over training fps).

    Returns
    -------
    ndarray of shape (M, C * len(LAGS)), lag-major.
    """
    lags = np.round(np.asarray(LAGS) * rate).astype(np.int64)
    idx = np.clip(frames[:, None] + lags[None, :], 0, len(chans) - 1)
    return chans[idx].reshape(len(frames), -1)


def fit_voter(chans: Sequence[FloatArray], frames: Sequence[int], radius: int = 12,
              ridge: float = 300.0, fps: float = 30.0) -> Voter:
    """Voter of one boundary from labelled trials.

    Parameters
    ----------
    chans : per trial, ndarray of shape (N_i, len(CHANNELS)) (`analysis.alignment.channels`).
    frames : per trial, the labelled boundary frame.
    radius : frames either side of each labelled boundary used as samples (and voting).
    ridge : penalty on the standardised weights.
    fps : frame rate of the trials.
    """
    if not len(chans) or len(chans) != len(frames):
        raise ValueError(f"{len(chans)} trials of signals for {len(frames)} boundary frames")
    xs, ys = [], []
    for c, f in zip(chans, frames, strict=True):
        around = np.arange(int(f) - radius, int(f) + radius + 1)
        xs.append(lagged(c, around))
        ys.append(int(f) - around)
    x, y = np.concatenate(xs), np.concatenate(ys).astype(float)
    mean, scale = x.mean(axis=0), x.std(axis=0) + 1e-9
    z = (x - mean) / scale
    a = np.column_stack([np.ones(len(z)), z])
    penalty = ridge * np.eye(a.shape[1])
    penalty[0, 0] = 0.0
    w = np.linalg.solve(a.T @ a + penalty, a.T @ y)
    return Voter(mean, scale, w[1:], float(w[0]), radius, fps)


def vote(v: Voter, chans: FloatArray, anchor: int, fps: float | None = None) -> int:
    """Median vote of the frames within ``v.radius`` of ``anchor``, moved at most
    ``v.radius / 2`` from it (a model learned on one kind of recording may only correct
    the rules, not overrule them, on another).

    Parameters
    ----------
    v : Voter
    chans : ndarray of shape (N, len(CHANNELS))
    anchor : int, the current estimate of the boundary.
    fps : float, optional
        Frame rate of ``chans`` (default: that of the voter).
    """
    rate, radius, frames = frames_around(anchor, v.radius, len(chans), v.fps, fps)
    if not len(frames):
        return anchor
    z = (lagged(chans, frames, rate) - v.mean) / v.scale
    votes = frames + rate * (v.intercept + z @ v.coef)
    return int(np.clip(round(float(np.median(votes))), anchor - radius // 2,
                       anchor + radius // 2))


def vote_all(bounds: dict[str, int | None], chans: FloatArray,
             voters: dict[str, Voter], fps: float | None = None) -> dict[str, int | None]:
    """Boundaries replaced by their voters' results, kept in the given order (each at
    least one frame after the previous one found)."""
    out: dict[str, int | None] = {}
    last = -1
    for name, f in bounds.items():
        if f is not None and name in voters:
            v = voters[name]
            f = round(v.weight * vote(v, chans, f, fps) + (1 - v.weight) * f)
        if f is not None:
            f = max(f, last + 1)
            last = f
        out[name] = f
    return out


def _voter_dict(v: Voter) -> dict[str, object]:
    d: dict[str, object] = {
        "radius": v.radius, "fps": v.fps, "weight": v.weight,
        "intercept": round(v.intercept, 6), "mean": np.round(v.mean, 6).tolist(),
        "scale": np.round(v.scale, 6).tolist(), "coef": np.round(v.coef, 6).tolist()}
    return d


def voters_to_json(voters: dict[str, Voter]) -> str:
    """JSON text of voters."""
    return json.dumps({"channels": list(CHANNELS), "lags": list(LAGS), "boundaries": {
        name: _voter_dict(v) for name, v in voters.items()}}, indent=1)


def _voter(d: dict, name: str, where: str) -> Voter:
    size = len(CHANNELS) * len(LAGS)
    arrs = [np.asarray(d[k], float) for k in ("mean", "scale", "coef")]
    if any(a.shape != (size,) for a in arrs):
        raise ModelFileError(f"{where}: {name}.mean/scale/coef must have {size} values each")
    return Voter(*arrs, float(d["intercept"]), int(d["radius"]), float(d.get("fps", 30.0)),
                 float(d.get("weight", 1.0)))


def voters_from_json(text: str, where: str = "voters") -> dict[str, Voter]:
    """Voters from `voters_to_json` text; `ModelFileError` when malformed."""
    try:
        data = json.loads(text)
        if data["channels"] != list(CHANNELS) or data["lags"] != list(LAGS):
            raise ModelFileError(f"{where}: channels/lags differ from {list(CHANNELS)} / "
                                 f"{list(LAGS)}")
        return {name: _voter(d, name, where) for name, d in data["boundaries"].items()}
    except (ValueError, KeyError, TypeError, AttributeError) as err:
        raise ModelFileError(f"{where}: not a TUG voter file ({err})") from err


@lru_cache(maxsize=1)
def shipped_voters() -> dict[str, Voter]:
    """The voters shipped with the package (empty when the file is absent)."""
    if not VOTERS_PATH.exists():
        return {}
    return voters_from_json(VOTERS_PATH.read_text(), str(VOTERS_PATH))
