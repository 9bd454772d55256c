"""Is a skeleton in metres? The one check every reader of 3D landmarks makes.

The project's 3D landmarks are metres. A file written by another tool in millimetres or
centimetres reads just as well as numbers and would give, e.g., gait speeds of 779 m/s with
exit 0. Bodies set the scale: a person's leg (hip to knee to ankle) is 0.4 m (a child) to
1.0 m (a tall adult), about 0.8 m; the same leg in centimetres is about 80 and in millimetres
about 800. `require_metres` measures the median leg over every frame and side where the three
landmarks are known (the arm, shoulder to elbow to wrist, about 0.55 m, when no leg is ever
seen: a seated, upper-body take) and refuses a body too large to be a person's in metres,
naming the unit its size fits best.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from iaso.errors import InputFileError
from iaso.skeleton import Landmark

#: Longest plausible median leg (hip-knee-ankle) in metres; 3x a tall adult's, 0.3x the
#: shortest leg (a child's 0.4 m) in decimetres.
MAX_LEG_M = 3.0
#: A typical adult's hip-knee-ankle length and shoulder-elbow-wrist length, metres.
TYPICAL_LEG_M = 0.8
TYPICAL_ARM_M = 0.55

#: Units a body's coordinates are found in, with their size in metres.
UNITS_M: dict[str, float] = {
    "decimetres": 0.1,
    "inches": 0.0254,
    "centimetres": 0.01,
    "millimetres": 0.001,
}

_LIMBS = {
    "leg (hip-knee-ankle)": (TYPICAL_LEG_M, (
        (Landmark.LEFT_HIP, Landmark.LEFT_KNEE, Landmark.LEFT_ANKLE),
        (Landmark.RIGHT_HIP, Landmark.RIGHT_KNEE, Landmark.RIGHT_ANKLE))),
    "arm (shoulder-elbow-wrist)": (TYPICAL_ARM_M, (
        (Landmark.LEFT_SHOULDER, Landmark.LEFT_ELBOW, Landmark.LEFT_WRIST),
        (Landmark.RIGHT_SHOULDER, Landmark.RIGHT_ELBOW, Landmark.RIGHT_WRIST))),
}


@dataclass(frozen=True)
class BodyScale:
    """The median length of one limb over a recording, in the file's own units."""

    limb: str
    median_length: float
    typical_m: float
    samples: int

    @property
    def metres_scale(self) -> float:
        """How many times a typical person's limb in metres this one is."""
        return self.median_length / self.typical_m

    def likely_unit(self) -> str:
        """The unit (`UNITS_M`) whose typical limb is nearest this one on a log scale."""
        ratio = self.metres_scale
        return min(UNITS_M, key=lambda u: abs(math.log(ratio * UNITS_M[u])))


def body_scale(points: npt.ArrayLike) -> BodyScale | None:
    """The median leg length of ``points`` (else the median arm length), or None when no
    frame has one whole limb.

    Parameters
    ----------
    points : array of shape (N, 33, 3)
        Landmarks (`iaso.skeleton.Landmark` order), NaN where missing.
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 3 or pts.shape[1:] != (len(Landmark), 3):
        raise ValueError(f"points must have shape (N, {len(Landmark)}, 3), got {pts.shape}")
    for limb, (typical, sides) in _LIMBS.items():
        chains = np.array(sides)  # (2 sides, 3 joints)
        joints = pts[:, chains]  # (N, 2, 3, 3)
        length = np.linalg.norm(np.diff(joints, axis=2), axis=-1).sum(axis=-1)  # (N, 2)
        length = length[np.isfinite(length)]
        if length.size:
            return BodyScale(limb, float(np.median(length)), typical, int(length.size))
    return None


def require_metres(points: npt.ArrayLike, source: str) -> BodyScale | None:
    """Refuse a skeleton whose limbs are far too long for a person measured in metres.

    Parameters
    ----------
    points : array of shape (N, 33, 3)
        Landmarks, NaN where missing.
    source : str
        The file they were read from, named in the message.

    Returns
    -------
    BodyScale or None
        The scale found (None when no frame has a whole leg or arm: nothing to judge by).

    Raises
    ------
    InputFileError
        ``{source}: median leg (hip-knee-ankle) 812.4 long, a person's is about 0.8 m:
        the coordinates look like millimetres; 3D landmarks must be in metres``.
    """
    scale = body_scale(points)
    if scale is None or scale.median_length <= MAX_LEG_M * scale.typical_m / TYPICAL_LEG_M:
        return scale
    raise InputFileError(
        f"{source}: median {scale.limb} {scale.median_length:.4g} long, a person's is about "
        f"{scale.typical_m:g} m: the coordinates look like {scale.likely_unit()}; 3D "
        "landmarks must be in metres (divide them by "
        f"{1 / UNITS_M[scale.likely_unit()]:g})")
