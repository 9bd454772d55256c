"""What the 3D view draws: bones coloured by side, joints, and a floor grid (Z-up metres)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from iaso.skeleton import BONES, Landmark
from replay.view3d import Bounds

FloatArray = npt.NDArray[np.float64]
LEFT_COLOUR = "#e8731a"  # orange: the subject's left
RIGHT_COLOUR = "#1f77d4"  # blue: the subject's right
CENTRE_COLOUR = "#555555"
GRID_COLOUR = "#cfcfcf"
BACKGROUND = "#ffffff"
BONE_INDEX = np.array([(int(a), int(b)) for a, b in BONES], dtype=np.int64)  # (B, 2)


def bone_side(a: Landmark, b: Landmark) -> str:
    """``"left"`` / ``"right"`` when both ends are on that side, else ``"centre"``."""
    return a.side if a.side == b.side and a.side != "centre" else "centre"


def bone_colours() -> list[str]:
    """Colour per bone of `BONES`."""
    table = {"left": LEFT_COLOUR, "right": RIGHT_COLOUR, "centre": CENTRE_COLOUR}
    return [table[bone_side(a, b)] for a, b in BONES]


def joint_colours() -> list[str]:
    table = {"left": LEFT_COLOUR, "right": RIGHT_COLOUR, "centre": CENTRE_COLOUR}
    return [table[lm.side] for lm in Landmark]


def bone_segments(points: FloatArray) -> FloatArray:
    """End points (B, 2, D) of every bone from ``points`` (33, D); NaN where an end is missing."""
    return np.asarray(points, dtype=float)[BONE_INDEX]


def floor_grid(bounds: Bounds, spacing_m: float = 0.5) -> FloatArray:
    """Grid lines (G, 2, 3) on the floor (``bounds.low[2]``) covering the data's footprint
    squared up and padded by one cell."""
    c = bounds.centre
    half = max(bounds.high[0] - bounds.low[0], bounds.high[1] - bounds.low[1]) / 2 + spacing_m
    lo_x = np.floor((c[0] - half) / spacing_m) * spacing_m
    lo_y = np.floor((c[1] - half) / spacing_m) * spacing_m
    n = int(np.ceil(2 * half / spacing_m)) + 1
    xs = lo_x + spacing_m * np.arange(n)
    ys = lo_y + spacing_m * np.arange(n)
    z = bounds.low[2]
    lines = [((x, ys[0], z), (x, ys[-1], z)) for x in xs]
    lines += [((xs[0], y, z), (xs[-1], y, z)) for y in ys]
    return np.array(lines, dtype=float)


PHASE_COLOURS = {
    "sitting": "#8c8c8c", "sit_to_stand": "#2ca02c", "walk_out": "#1f77b4", "turn": "#d62728",
    "walk_back": "#9467bd", "turn_to_sit": "#ff7f0e", "pause": "#e0c020",
    "unlabelled": "#e6e6e6",
}
_SPARE = ("#17becf", "#bcbd22", "#e377c2", "#7f7f7f", "#8c564b")


def phase_colour(phase: str) -> str:
    """Colour of a TUG phase name (stable for names outside the known set too)."""
    if phase in PHASE_COLOURS:
        return PHASE_COLOURS[phase]
    return _SPARE[sum(map(ord, phase)) % len(_SPARE)]
