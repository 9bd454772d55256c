"""Robust statistics shared by the analyses (pure numpy)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

#: The median absolute deviation of a Gaussian times this is its standard deviation.
MAD_TO_SD = 1.4826


def robust_sd(x: npt.ArrayLike, axis: int | None = None) -> npt.NDArray[np.float64] | float:
    """The standard deviation of ``x`` as its median absolute deviation from the median
    gives it (`MAD_TO_SD` times the MAD): blind to a few outliers. Along ``axis`` (None:
    over everything, a float)."""
    a = np.asarray(x, dtype=np.float64)
    med = np.median(a, axis=axis, keepdims=True)
    out = MAD_TO_SD * np.median(np.abs(a - med), axis=axis)
    return float(out) if axis is None else out
