"""Smoothing of 3D landmark trajectories: One-Euro (causal, live) and zero-phase Butterworth
(offline).

One-Euro: Casiez, Roussel & Vogel, "1€ Filter: A Simple Speed-based Low-pass Filter for Noisy
Input in Interactive Systems", CHI 2012. A first-order low-pass whose cut-off rises with the
speed, ``fc = min_cutoff_hz + beta * |dx/dt|``: still joints are smoothed hard, moving ones
follow with little lag.

Butterworth: forward-backward (``scipy.signal.sosfiltfilt``), so no phase lag. Two passes of an
order-n filter attenuate by 3 dB at a lower frequency than one; the design cut-off is
corrected (Winter, *Biomechanics and Motor Control of Human Movement*, 4th ed., 3.4.4.3) so
that the -3 dB point of the whole filter is ``cutoff_hz``.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from iaso.errors import UsageError

FloatArray = npt.NDArray[np.float64]


def _alpha(cutoff_hz: FloatArray | float, dt_s: FloatArray | float) -> FloatArray:
    """Smoothing factor of a first-order low-pass with this cut-off and step."""
    tau = 1.0 / (2.0 * math.pi * np.asarray(cutoff_hz))
    return 1.0 / (1.0 + tau / dt_s)


class OneEuroFilter:
    """Causal One-Euro filter of landmark arrays, element-wise and NaN-aware.

    Call it once per frame with ``(t_s, points)``; points of any fixed shape, typically
    (33, 3) metres. A NaN input gives a NaN output and leaves that element's state alone;
    an element unseen for more than ``max_gap_s`` restarts from its next value.

    Parameters
    ----------
    min_cutoff_hz : float
        Cut-off when still (lower: smoother when still, more lag).
    beta : float
        Cut-off increase per unit of speed (s/m for metres): higher follows fast moves closer.
    d_cutoff_hz : float
        Cut-off of the speed estimate.
    max_gap_s : float
        Longer gaps reset the element.
    """

    def __init__(self, *, min_cutoff_hz: float = 1.0, beta: float = 20.0,
                 d_cutoff_hz: float = 1.0, max_gap_s: float = 0.25) -> None:
        for name, v in (("min_cutoff_hz", min_cutoff_hz), ("d_cutoff_hz", d_cutoff_hz),
                        ("max_gap_s", max_gap_s)):
            if not v > 0:
                raise UsageError(f"OneEuroFilter: {name} must be positive, got {v}")
        if not beta >= 0:
            raise UsageError(f"OneEuroFilter: beta must be >= 0, got {beta}")
        self.min_cutoff_hz = min_cutoff_hz
        self.beta = beta
        self.d_cutoff_hz = d_cutoff_hz
        self.max_gap_s = max_gap_s
        self.reset()

    def reset(self) -> None:
        """Forget all state."""
        self._x: FloatArray | None = None
        self._dx: FloatArray | None = None
        self._t_seen: FloatArray | None = None
        self._t_last: float | None = None

    def __call__(self, t_s: float, points: FloatArray) -> FloatArray:
        """Filter one frame.

        Parameters
        ----------
        t_s : float
            Time stamp in seconds, increasing.
        points : ndarray of shape (33, 3) (any fixed shape)

        Returns
        -------
        ndarray of the same shape; NaN where the input is NaN.
        """
        x = np.asarray(points, dtype=np.float64)
        if self._x is None:
            self._x = np.full(x.shape, np.nan)
            self._dx = np.zeros(x.shape)
            self._t_seen = np.full(x.shape, -np.inf)
        elif x.shape != self._x.shape:
            raise ValueError(f"OneEuroFilter: points must keep shape {self._x.shape}, "
                             f"got {x.shape}")
        if self._t_last is not None and not t_s > self._t_last:
            raise ValueError(f"OneEuroFilter: time stamps must increase, got {t_s} after "
                             f"{self._t_last}")
        seen = np.isfinite(x)
        fresh = seen & (~np.isfinite(self._x) | (t_s - self._t_seen > self.max_gap_s))
        dt = t_s - self._t_seen  # per element: time since it was last seen
        cont = seen & ~fresh
        out = np.full(x.shape, np.nan)
        if cont.any():
            d = dt[cont]
            dx = (x[cont] - self._x[cont]) / d
            a_d = _alpha(self.d_cutoff_hz, d)
            dx_hat = self._dx[cont] + a_d * (dx - self._dx[cont])
            cutoff = self.min_cutoff_hz + self.beta * np.abs(dx_hat)
            a = _alpha(cutoff, d)
            out[cont] = self._x[cont] + a * (x[cont] - self._x[cont])
            self._dx[cont] = dx_hat
        out[fresh] = x[fresh]
        self._dx[fresh] = 0.0
        self._x[seen] = out[seen]
        self._t_seen[seen] = t_s
        self._t_last = t_s
        return out


def finite_runs(mask: npt.NDArray[np.bool_]) -> list[tuple[int, int]]:
    """Start and stop (exclusive) of each run of True in a 1-D mask."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    edges = np.flatnonzero(np.diff(m.astype(np.int8)))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist(), strict=True))


def butterworth_zero_phase(points: FloatArray, fps: float, cutoff_hz: float = 6.0,
                           order: int = 2) -> FloatArray:
    """Zero-phase low-pass of trajectories, each finite run filtered on its own.

    Parameters
    ----------
    points : ndarray of shape (F, L, 3) (or (F, ...))
        Trajectories along axis 0; NaN gaps stay NaN.
    fps : float
        Frame rate.
    cutoff_hz : float
        -3 dB frequency of the whole (forward-backward) filter; 6 Hz keeps human movement
        (most power below 3 Hz) and removes landmark jitter.
    order : int
        Order of each pass (the response falls as an order ``2 * order`` filter).

    Returns
    -------
    ndarray of the same shape. Runs shorter than scipy's default padding are filtered with
    the padding they allow; runs of fewer than 3 frames are returned unfiltered.
    """
    x = np.asarray(points, dtype=np.float64)
    if x.ndim < 1 or x.shape[0] == 0:
        raise ValueError(f"points must have shape (F, ...) with F > 0, got {x.shape}")
    if not fps > 0:
        raise UsageError(f"fps must be positive, got {fps}")
    if not 0 < cutoff_hz < fps / 2:
        raise UsageError(f"cutoff_hz must be between 0 and fps/2 = {fps / 2}, got {cutoff_hz}")
    if order < 1:
        raise UsageError(f"order must be at least 1, got {order}")
    correction = (2.0 ** 0.5 - 1.0) ** (1.0 / (2 * order))
    design_hz = min(cutoff_hz / correction, 0.99 * fps / 2)
    from scipy.signal import butter  # here: a live take (One-Euro only) never imports it

    sos = butter(order, design_hz, btype="low", fs=fps, output="sos")
    flat = x.reshape(x.shape[0], -1)
    out = flat.copy()
    finite = np.isfinite(flat)
    full = finite.all(axis=0)
    if full.any() and flat.shape[0] >= 3:
        out[:, full] = _filt(sos, flat[:, full])
    for j in np.flatnonzero(~full):
        for start, stop in finite_runs(finite[:, j]):
            if stop - start >= 3:
                out[start:stop, j] = _filt(sos, flat[start:stop, j:j + 1])[:, 0]
    return out.reshape(x.shape)


def _filt(sos: FloatArray, block: FloatArray) -> FloatArray:
    from scipy.signal import sosfiltfilt

    padlen = min(3 * (2 * len(sos) + 1), block.shape[0] - 1)
    return sosfiltfilt(sos, block, axis=0, padlen=padlen)
