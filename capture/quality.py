"""The quality figures of a live take (``session.json`` ``quality``), accumulated as it goes.

The figures are those of `triangulation.quality.quality_summary` (which ``iaso process``
computes on a whole take at once); here each instant's triangulation is counted and
forgotten, so a take of any length holds the same few kilobytes: shares and swaps are
counts, bone-length variation running moments, and reprojection quantiles come from a
histogram with 0.5 % bins (`capture.streaming`).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from capture.streaming import LogHistogram, RunningMoments
from iaso.skeleton import LIMB_JOINTS, N_LANDMARKS
from triangulation.landmarks import Triangulated
from triangulation.quality import LEG_BONES
from triangulation.robust import RobustResult

FloatArray = npt.NDArray[np.float64]
_LIMB = np.array([int(j) for j in LIMB_JOINTS])
_BONES = np.array([(int(a), int(b)) for a, b in LEG_BONES.values()])
_SHARES = ("multi_view", "single_view", "missing")


def world_landmarks_result(points: FloatArray) -> Triangulated:
    """A single-camera take as a `Triangulated`: MediaPipe world landmarks, one view each,
    nothing reprojected. points : ndarray of shape (F, 33, 3)."""
    ncams = np.isfinite(points).all(axis=-1).astype(np.int64)
    return Triangulated(points, np.full(ncams.shape, np.nan), ncams,
                        np.full((1, *ncams.shape), np.nan), np.zeros((1, *ncams.shape), bool))


def _number(v: float) -> float | None:
    """JSON-friendly float as `triangulation.quality` writes them: None for NaN."""
    return None if not math.isfinite(v) else round(float(v), 4)


def _bone_lengths(points: FloatArray) -> FloatArray:
    """(F, 4) lengths of the `LEG_BONES` in ``points`` (F, 33, 3); NaN where a joint is."""
    return np.linalg.norm(points[:, _BONES[:, 0]] - points[:, _BONES[:, 1]], axis=-1)


class _BoneVariation:
    def __init__(self) -> None:
        self.moments = RunningMoments(len(LEG_BONES))

    def add(self, points: FloatArray) -> None:
        self.moments.add(_bone_lengths(points))

    def summary(self) -> dict[str, float | None]:
        """As `triangulation.quality.bone_length_cv`: per bone and the worse side."""
        m = self.moments
        out: dict[str, float | None] = {}
        for c, name in enumerate(LEG_BONES):
            out[name] = _number(100 * m.std[c] / m.mean[c]) if m.n[c] >= 2 else None
        for bone in ("thigh", "shank"):
            sides = [out[f"{s}_{bone}"] for s in ("left", "right")
                     if out[f"{s}_{bone}"] is not None]
            out[bone] = max(sides) if sides else None
        return out


class TakeQuality:
    """The ``quality`` of a take, fed batch by batch.

    Parameters
    ----------
    camera_names : tuple of str, or None
        The calibrated cameras (``mode = "multi"``); None for a single-camera take (MediaPipe
        world landmarks, nothing reprojected).
    """

    def __init__(self, camera_names: tuple[str, ...] | None) -> None:
        self.camera_names = camera_names
        self.frames = 0
        self._shares = np.zeros((2, len(_SHARES)), dtype=np.int64)  # all, limb joints
        self._swaps = np.zeros(len(camera_names or ()), dtype=np.int64)
        self._reprojection = {"limb": LogHistogram(1e-4, 1e4), "all": LogHistogram(1e-4, 1e4)}
        self._raw, self._final = _BoneVariation(), _BoneVariation()

    def add(self, raw: RobustResult | None, raw_points: FloatArray,
            final_points: FloatArray) -> None:
        """One batch of F instants.

        raw : the triangulation (F frames) of a calibrated take; None for a single camera.
        raw_points, final_points : ndarray of shape (F, 33, 3), before and after smoothing.
        """
        self.frames += raw_points.shape[0]
        if raw is not None:
            multi = raw.ncams >= 2
            single, points = raw.single_view, raw.points
            err = np.where(raw.used & multi[None], raw.view_err_px, np.nan)
            self._reprojection["all"].add(err)
            self._reprojection["limb"].add(err[:, :, _LIMB])
            self._swaps += raw.swapped.sum(axis=1)
        else:
            points = raw_points
            single = np.isfinite(points).all(axis=-1)
            multi = np.zeros_like(single)
        missing = ~np.isfinite(points).all(axis=-1)
        for row, cols in ((0, slice(None)), (1, _LIMB)):
            self._shares[row] += [int(m[:, cols].sum()) for m in (multi, single, missing)]
        self._raw.add(points)
        self._final.add(final_points)

    def summary(self) -> dict:
        """The dict for ``session.json`` ``quality`` (empty before the first instant)."""
        if self.frames == 0:
            return {}
        totals = (self.frames * N_LANDMARKS, self.frames * len(_LIMB))
        share = {f"{prefix}{name}": _number(self._shares[row, k] / totals[row])
                 for row, prefix in ((0, ""), (1, "limb_")) for k, name in enumerate(_SHARES)}
        out: dict = {"mode": "multi" if self.camera_names is not None else "single",
                     "frames": self.frames}
        if self.camera_names is not None:
            out["reprojection_px"] = {part: self._quantiles(h)
                                      for part, h in self._reprojection.items()}
        out["share"] = share
        out["swaps_corrected"] = {n: int(s) for n, s in
                                  zip(self.camera_names or (), self._swaps, strict=True)}
        out["bone_length_cv_percent"] = {"raw": self._raw.summary(),
                                         "final": self._final.summary()}
        return out

    @staticmethod
    def _quantiles(h: LogHistogram) -> dict[str, float | None]:
        if h.n == 0:
            return {"median": None, "p90": None, "n": 0}
        return {"median": _number(h.quantile(0.5)), "p90": _number(h.quantile(0.9)),
                "n": h.n}
