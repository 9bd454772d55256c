"""The body signals the boundary voters read (`CHANNELS`), one column each (pure numpy)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from analysis.events import Bout
from analysis.features import TugSignals

FloatArray = npt.NDArray[np.float64]

#: The signals, in column order of `channels`. ``turn_rate`` is how fast the shoulder and
#: hip lines turn about the vertical (`analysis.features.TugSignals.rotation_rate_deg_s`),
#: blind to a left/right swap; the body heading's rate, which a swap turns by 180 deg in a
#: frame, put the boundaries of trials with five 0.3 s swaps 2.5 points of frames wrong.
CHANNELS = ("height_rel", "height_rate", "trunk_pitch", "trunk_pitch_rate", "head_speed",
            "pelvis_speed", "forward_velocity", "shoulder_line_dev", "hip_line_dev",
            "turn_rate", "head_height_rate", "head_forward_velocity", "head_height_rel",
            "from_seat_m", "to_far_point_m", "travel_direction")

#: The channels made of the shoulder and hip lines' orientations, which one camera's depth
#: turns to noise (`analysis.events.lines_reliable`).
LINE_CHANNELS = ("shoulder_line_dev", "hip_line_dev", "turn_rate")
#: The other channels, in `CHANNELS` order: what the voters read where the lines are noise.
CHANNELS_WITHOUT_LINES = tuple(c for c in CHANNELS if c not in LINE_CHANNELS)
_WITHOUT_LINES = [CHANNELS.index(c) for c in CHANNELS_WITHOUT_LINES]


def without_lines(chans: FloatArray) -> FloatArray:
    """`channels` (N, len(CHANNELS)) without the `LINE_CHANNELS` columns."""
    return chans[:, _WITHOUT_LINES]


def bout_channels(sig: TugSignals, bout: Bout) -> FloatArray:
    """`channels` with the seat and the turn point of one standing bout."""
    far = float(sig.path_m[bout.turn]) if bout.turn >= 0 else None
    return channels(sig, bout.chair_m, far)


def channels(sig: TugSignals, chair_m: float | None = None,
             far_m: float | None = None) -> FloatArray:
    """The `CHANNELS` of a recording; shape (N, len(CHANNELS)), each blind to a left/right
    swap of the landmarks but for the noise of the swap's edges.

    ``chair_m`` and ``far_m`` are the seat and the farthest point of the trial along the
    walking axis (`analysis.events.Bout`); by default the median position of the frames
    with the pelvis low and the farthest position of the recording.
    """
    stand_h = sig.height_m / np.where(sig.height_rel > 0, sig.height_rel, np.nan)
    stand_h = float(np.nanmedian(stand_h)) if np.isfinite(stand_h).any() else 1.0
    cols = (sig.height_rel, sig.rate(sig.height_m), sig.trunk_pitch_deg,
            sig.rate(sig.trunk_pitch_deg), sig.head_speed, sig.speed,
            sig.forward_velocity, sig.line_dev_deg, sig.hip_line_dev_deg,
            sig.rotation_rate_deg_s, sig.rate(sig.head_height_m),
            sig.rate(sig.head_path_m), sig.head_height_m / stand_h,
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
