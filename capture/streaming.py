"""Summaries of values that keep coming, in memory that does not grow with the take.

A take can run all day, so its figures (reprojection errors, bone lengths, latencies) are
accumulated, not kept: quantiles from a histogram with logarithmic bins (each bin 0.5 %
wide, so a median or p95 is within 0.25 % of the exact one; HdrHistogram's idea), means and
variances by Welford's update (exact up to rounding). Pure numpy, no threads.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


class LogHistogram:
    """Counts of positive values in bins ``lo * ratio**k`` .. ``lo * ratio**(k+1)``.

    Values at or below ``lo`` go to the first bin, values at or above ``hi`` to the last;
    NaN is ignored. The exact maximum and count are kept beside the bins.

    Parameters
    ----------
    lo, hi : float
        The range resolved (same unit as the values).
    ratio : float
        Width of a bin as the ratio of its edges (1.005: 0.5 %).
    """

    def __init__(self, lo: float, hi: float, ratio: float = 1.005) -> None:
        if not 0 < lo < hi or ratio <= 1:
            raise ValueError(f"need 0 < lo < hi and ratio > 1, got {lo}, {hi}, {ratio}")
        self.lo, self.ratio = lo, ratio
        self._log_lo, self._log_ratio = math.log(lo), math.log(ratio)
        self.counts = np.zeros(math.ceil(math.log(hi / lo) / self._log_ratio) + 1,
                               dtype=np.int64)
        self.n = 0
        self.max = -math.inf

    def add(self, values: npt.ArrayLike) -> None:
        """Count ``values`` (any shape; NaN skipped)."""
        v = np.asarray(values, dtype=np.float64).ravel()
        v = v[np.isfinite(v)]
        if not v.size:
            return
        k = np.floor((np.log(np.maximum(v, self.lo)) - self._log_lo) / self._log_ratio)
        np.add.at(self.counts, np.clip(k.astype(np.int64), 0, self.counts.size - 1), 1)
        self.n += int(v.size)
        self.max = max(self.max, float(v.max()))

    def add_one(self, value: float) -> None:
        """`add` of one float, without the array overhead (latencies, one per instant)."""
        if value != value:
            return
        k = int((math.log(max(value, self.lo)) - self._log_lo) // self._log_ratio)
        self.counts[min(max(k, 0), self.counts.size - 1)] += 1
        self.n += 1
        if value > self.max:
            self.max = value

    def quantile(self, q: float) -> float:
        """The ``q`` quantile (0..1) as the geometric centre of its bin; NaN when empty.
        Uses numpy's default (linear) rank ``q * (n - 1)``, rounded to the nearest value."""
        if self.n == 0:
            return math.nan
        rank = round(q * (self.n - 1))
        k = int(np.searchsorted(np.cumsum(self.counts), rank + 1))
        centre = math.exp(self._log_lo + (k + 0.5) * self._log_ratio)
        return min(centre, self.max)


class RunningMoments:
    """Count, mean and (population) variance of a stream of values, per column.

    Parameters
    ----------
    columns : int
        Independent series (e.g. the four leg bones).
    """

    def __init__(self, columns: int) -> None:
        self.n = np.zeros(columns, dtype=np.int64)
        self.mean = np.zeros(columns)
        self._m2 = np.zeros(columns)

    def add(self, rows: FloatArray) -> None:
        """Rows of shape (N, columns); NaN entries are skipped column by column."""
        x = np.asarray(rows, dtype=np.float64)
        for c in range(self.n.size):
            v = x[:, c][np.isfinite(x[:, c])]
            if not v.size:
                continue
            # Chan et al.'s parallel update: the batch's own moments merged into the total
            n_b, mean_b = v.size, float(v.mean())
            m2_b = float(((v - mean_b) ** 2).sum())
            n_a = int(self.n[c])
            n = n_a + n_b
            delta = mean_b - self.mean[c]
            self.mean[c] += delta * n_b / n
            self._m2[c] += m2_b + delta * delta * n_a * n_b / n
            self.n[c] = n

    @property
    def std(self) -> FloatArray:
        """Population standard deviation (numpy's default ``ddof=0``); NaN where empty."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.n > 0, np.sqrt(self._m2 / np.maximum(self.n, 1)), np.nan)
