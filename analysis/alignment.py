"""Refining phase boundaries by aligning to the average movement around them (pure numpy).

A *template* is, for one boundary, the mean and variance of a few body signals (see
`CHANNELS`) in a window of +-``half_window`` frames around the labelled boundary, over
training trials. To place the boundary in a new trial, the template is slid over
+-``search`` frames around the rule estimate of `analysis.segmentation` and the frame
with the smallest variance-weighted squared distance wins (a matched filter: the whole
shape of the movement, e.g. the head going forward and down as the trunk leans before a
rise, rather than one threshold crossing). The boundary is then
``weight * (aligned + shift) + (1 - weight) * rule``; the weights are chosen by cross-validation
on the training trials (`analysis.training`), 0 where alignment does not help.

Templates ship as JSON (``analysis/tug_templates.json``, written by
``scripts/evaluate_tug.py --fit``).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import numpy.typing as npt

from analysis.errors import ModelFileError
from analysis.events import Bout
from analysis.features import TugSignals
from analysis.signals import derivative

FloatArray = npt.NDArray[np.float64]

#: Signals the templates are made of, in column order of `channels`.
CHANNELS = ("height_rel", "height_rate", "trunk_pitch", "trunk_pitch_rate", "head_speed",
            "pelvis_speed", "forward_velocity", "shoulder_line_dev", "hip_line_dev",
            "turn_rate", "head_height_rate", "head_forward_velocity", "head_height_rel",
            "from_seat_m", "to_far_point_m", "travel_direction")


def bout_channels(sig: TugSignals, bout: Bout) -> FloatArray:
    """`channels` with the seat and the turn point of one standing bout."""
    far = float(sig.path_m[bout.turn]) if bout.turn >= 0 else None
    return channels(sig, bout.chair_m, far)
#: Shipped templates.
TEMPLATES_PATH = Path(__file__).with_name("tug_templates.json")
#: Variance floor, as a fraction of each channel's overall spread (keeps a channel that
#: happens to be constant in the training windows from dominating).
VAR_FLOOR = 0.05


@dataclass(frozen=True)
class Template:
    """Average signals around one boundary.

    Attributes
    ----------
    mean, var : ndarray of shape (2 * half_window + 1, len(CHANNELS))
    half_window : int, frames either side of the boundary.
    search : int, frames either side of the rule estimate searched.
    weight : float, 0-1, share of the aligned frame in the final boundary.
    shift : int, frames added to the aligned frame (its median lag behind the labels).
    fps : float, frame rate of the training trials (frames above are at this rate; other
        rates are scaled).
    """

    mean: FloatArray
    var: FloatArray
    half_window: int
    search: int
    weight: float
    shift: int = 0
    fps: float = 30.0


def channels(sig: TugSignals, chair_m: float | None = None,
             far_m: float | None = None) -> FloatArray:
    """The `CHANNELS` of a recording; shape (N, len(CHANNELS)).

    ``chair_m`` and ``far_m`` are the seat and the farthest point of the trial along the
    walking axis (`analysis.events.Bout`); by default the median position of the frames
    with the pelvis low and the farthest position of the recording.
    """
    f = sig.fps
    stand_h = sig.height_m / np.where(sig.height_rel > 0, sig.height_rel, np.nan)
    stand_h = float(np.nanmedian(stand_h)) if np.isfinite(stand_h).any() else 1.0
    cols = (sig.height_rel, derivative(sig.height_m, f), sig.trunk_pitch_deg,
            derivative(sig.trunk_pitch_deg, f), sig.head_speed, sig.speed,
            sig.forward_velocity, sig.line_dev_deg, sig.hip_line_dev_deg,
            np.abs(derivative(sig.body_heading_deg, f)), derivative(sig.head_height_m, f),
            derivative(sig.head_path_m, f), sig.head_height_m / stand_h,
            *_path_channels(sig, chair_m, far_m), travel_direction_deg(sig))
    x = np.stack(cols, axis=1)
    return np.where(np.isfinite(x), x, 0.0)


def _path_channels(sig: TugSignals, chair_m: float | None, far_m: float | None
                   ) -> tuple[FloatArray, FloatArray]:
    """Pelvis distance along the walkway from the seat and to the farthest point."""
    if chair_m is None:
        low = sig.height_rel < 0.8
        chair_m = float(np.median(sig.path_m[low])) if low.any() else float(sig.path_m[0])
    if far_m is None:
        far_m = float(np.max(sig.path_m))
    return sig.path_m - chair_m, far_m - sig.path_m


def travel_direction_deg(sig: TugSignals) -> FloatArray:
    """Angle (0-180 degrees) between the pelvis velocity and the walking axis: 0 walking
    away from the seat, 180 back to it, about 90 while turning (or when still); (N,)."""
    lateral = sig.velocity_xy @ np.array([-sig.axis_xy[1], sig.axis_xy[0]])
    return np.degrees(np.arctan2(np.abs(lateral), sig.forward_velocity))


def window(x: FloatArray, frame: int, half_window: int) -> FloatArray:
    """Rows ``frame - half_window .. frame + half_window`` of ``x`` (N, C), edges held."""
    idx = np.clip(np.arange(frame - half_window, frame + half_window + 1), 0, len(x) - 1)
    return x[idx]


def fit_template(chans: Sequence[FloatArray], frames: Sequence[int], half_window: int = 20,
                 search: int = 15, weight: float = 1.0, fps: float = 30.0) -> Template:
    """Template of one boundary from labelled trials.

    Parameters
    ----------
    chans : per trial, ndarray of shape (N_i, len(CHANNELS)) (see `channels`).
    frames : per trial, the labelled boundary frame.
    """
    if not len(chans) or len(chans) != len(frames):
        raise ValueError(f"{len(chans)} trials of signals for {len(frames)} boundary frames")
    w = np.stack([window(c, int(f), half_window) for c, f in zip(chans, frames, strict=True)])
    spread = w.reshape(-1, w.shape[2]).std(axis=0)
    return Template(w.mean(axis=0), w.var(axis=0) + (VAR_FLOOR * spread) ** 2 + 1e-12,
                    half_window, search, weight, fps=fps)


def frames_around(anchor: int, reach: int, n: int, model_fps: float, fps: float | None
                  ) -> tuple[float, int, npt.NDArray[np.int64]]:
    """For a model learned at ``model_fps`` used on ``n`` frames at ``fps`` (default the
    same): (frames of the recording per model frame, ``reach`` in recording frames (>= 1),
    the recording's frames within that reach of ``anchor``)."""
    rate = 1.0 if fps is None else fps / model_fps
    reach = max(1, round(reach * rate))
    return rate, reach, np.arange(max(0, anchor - reach), min(n, anchor + reach + 1))


def align(t: Template, chans: FloatArray, anchor: int, fps: float | None = None) -> int:
    """Frame within ``t.search`` of ``anchor`` where the signals best match the template.

    Parameters
    ----------
    t : Template
    chans : ndarray of shape (N, len(CHANNELS))
    anchor : int, the rule estimate of the boundary.
    fps : float, optional
        Frame rate of ``chans`` (default: that of the template).
    """
    rate, _, cands = frames_around(anchor, t.search, len(chans), t.fps, fps)
    if not len(cands):
        return anchor
    offs = np.round(np.arange(-t.half_window, t.half_window + 1) * rate).astype(np.int64)
    idx = np.clip(cands[:, None] + offs[None, :], 0, len(chans) - 1)
    cost = (((chans[idx] - t.mean) ** 2) / t.var).sum(axis=(1, 2))
    return int(cands[int(np.argmin(cost))])


def refine(bounds: dict[str, int | None], chans: FloatArray,
           templates: dict[str, Template], fps: float | None = None
           ) -> dict[str, int | None]:
    """Boundaries moved towards their aligned frames by each template's weight, kept in
    the given order (each at least one frame after the previous one found)."""
    out: dict[str, int | None] = {}
    last = -1
    for name, f in bounds.items():
        t = templates.get(name)
        if f is not None and t is not None and t.weight > 0:
            rate = 1.0 if fps is None else fps / t.fps
            aligned = align(t, chans, f, fps) + t.shift * rate
            f = round(t.weight * aligned + (1 - t.weight) * f)
        if f is not None:
            f = max(f, last + 1)
            last = f
        out[name] = f
    return out


def templates_to_json(templates: dict[str, Template]) -> str:
    """JSON text of templates (only those with a weight > 0 are kept)."""
    data = {"channels": list(CHANNELS), "boundaries": {
        name: {"half_window": t.half_window, "search": t.search, "weight": t.weight,
               "shift": t.shift, "fps": t.fps, "mean": np.round(t.mean, 5).tolist(),
               "var": np.round(t.var, 7).tolist()}
        for name, t in templates.items() if t.weight > 0}}
    return json.dumps(data, indent=1)


def templates_from_json(text: str, where: str = "templates") -> dict[str, Template]:
    """Templates from `templates_to_json` text; `ModelFileError` when malformed."""
    try:
        data = json.loads(text)
        if data["channels"] != list(CHANNELS):
            raise ModelFileError(f"{where}: channels {data['channels']} differ from "
                                 f"{list(CHANNELS)}")
        out = {}
        for name, d in data["boundaries"].items():
            mean, var = np.asarray(d["mean"], float), np.asarray(d["var"], float)
            shape = (2 * int(d["half_window"]) + 1, len(CHANNELS))
            if mean.shape != shape or var.shape != shape:
                raise ModelFileError(f"{where}: {name}.mean/var must be {shape}, got "
                                     f"{mean.shape}/{var.shape}")
            out[name] = Template(mean, var, int(d["half_window"]), int(d["search"]),
                                 float(d["weight"]), int(d.get("shift", 0)),
                                 float(d.get("fps", 30.0)))
        return out
    except (ValueError, KeyError, TypeError) as err:
        raise ModelFileError(f"{where}: not a TUG template file ({err})") from err


@lru_cache(maxsize=1)
def shipped_templates() -> dict[str, Template]:
    """The templates shipped with the package (empty when the file is absent)."""
    if not TEMPLATES_PATH.exists():
        return {}
    return templates_from_json(TEMPLATES_PATH.read_text(), str(TEMPLATES_PATH))
