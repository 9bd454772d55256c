"""An orbit camera for the 3D stickman: pure numpy, orthographic, equal aspect.

Points are first turned so the session's up axis becomes +z (`z_up_rotation`), then seen
from ``azimuth_deg`` (around +z, 0 = looking along -x) and ``elevation_deg`` (above the
floor), scaled so ``extent_m`` fills the shorter side of the viewport times ``zoom``.
Screen coordinates are pixels, x right, y down (Tk and PIL convention).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from iaso.session import UP_AXES

FloatArray = npt.NDArray[np.float64]
_ROT = {
    "+z": ((1, 0, 0), (0, 1, 0), (0, 0, 1)),
    "-z": ((1, 0, 0), (0, -1, 0), (0, 0, -1)),
    "+y": ((1, 0, 0), (0, 0, -1), (0, 1, 0)),
    "-y": ((1, 0, 0), (0, 0, 1), (0, -1, 0)),
    "+x": ((0, 0, -1), (0, 1, 0), (1, 0, 0)),
    "-x": ((0, 0, 1), (0, 1, 0), (-1, 0, 0)),
}


def z_up_rotation(up_axis: str) -> FloatArray:
    """Proper rotation (3, 3) taking the unit vector of ``up_axis`` (one of `UP_AXES`) to +z."""
    if up_axis not in UP_AXES:
        raise ValueError(f"up axis must be one of {', '.join(UP_AXES)}, got {up_axis!r}")
    return np.array(_ROT[up_axis], dtype=float)


def to_z_up(points: FloatArray, up_axis: str) -> FloatArray:
    """``points`` of shape (..., 3) expressed with +z up; NaN stays NaN."""
    return np.asarray(points, dtype=float) @ z_up_rotation(up_axis).T


@dataclass(frozen=True)
class Bounds:
    """Box around the data (Z-up): ``low``/``high`` of shape (3,), metres."""

    low: FloatArray
    high: FloatArray

    @property
    def centre(self) -> FloatArray:
        return (self.low + self.high) / 2

    @property
    def extent_m(self) -> float:
        """Largest side, at least 0.5 m so a single still point still gets a view."""
        return float(max(0.5, np.max(self.high - self.low)))

    @classmethod
    def of(cls, points: FloatArray, *, percentile: float = 0.5) -> Bounds:
        """Bounds of all finite ``points`` (..., 3), trimmed by ``percentile`` per axis
        against the odd wild triangulation; a unit box at the origin when nothing is finite."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        p = p[np.isfinite(p).all(axis=1)]
        if not len(p):
            return cls(np.full(3, -0.5), np.full(3, 0.5))
        low = np.percentile(p, percentile, axis=0)
        high = np.percentile(p, 100 - percentile, axis=0)
        return cls(low, high)


@dataclass
class OrbitView:
    """Orbit camera over a viewport of ``width`` x ``height`` pixels."""

    width: int = 640
    height: int = 480
    azimuth_deg: float = -60.0
    elevation_deg: float = 20.0
    zoom: float = 1.0
    target: FloatArray = field(default_factory=lambda: np.zeros(3))
    extent_m: float = 2.0

    @classmethod
    def framing(cls, bounds: Bounds, width: int, height: int, **kw) -> OrbitView:
        """A view centred on ``bounds`` with the whole box in sight."""
        return cls(width=width, height=height, target=bounds.centre.copy(),
                   extent_m=bounds.extent_m * 1.25, **kw)

    def axes(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(right, up, towards_viewer) unit vectors of the screen, each (3,), world Z-up."""
        a, e = np.radians(self.azimuth_deg), np.radians(self.elevation_deg)
        right = np.array([-np.sin(a), np.cos(a), 0.0])
        up = np.array([-np.sin(e) * np.cos(a), -np.sin(e) * np.sin(a), np.cos(e)])
        towards = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
        return right, up, towards

    @property
    def pixels_per_m(self) -> float:
        return self.zoom * min(self.width, self.height) / self.extent_m

    def project(self, points: FloatArray) -> FloatArray:
        """Screen pixels (..., 2) of Z-up ``points`` (..., 3); NaN in, NaN out."""
        right, up, _ = self.axes()
        rel = np.asarray(points, dtype=float) - self.target
        s = self.pixels_per_m
        out = np.empty((*rel.shape[:-1], 2))
        out[..., 0] = self.width / 2 + s * (rel @ right)
        out[..., 1] = self.height / 2 - s * (rel @ up)
        return out

    def depth(self, points: FloatArray) -> FloatArray:
        """Distance towards the viewer (..., ) of ``points`` (..., 3): larger is nearer."""
        return (np.asarray(points, dtype=float) - self.target) @ self.axes()[2]

    def orbit(self, d_azimuth_deg: float, d_elevation_deg: float) -> None:
        """Turn the camera; elevation stays within +-89 degrees (never flips over)."""
        self.azimuth_deg = (self.azimuth_deg + d_azimuth_deg + 180.0) % 360.0 - 180.0
        self.elevation_deg = float(np.clip(self.elevation_deg + d_elevation_deg, -89.0, 89.0))

    def zoom_by(self, factor: float) -> None:
        """Multiply the zoom, kept within 0.1x .. 20x."""
        self.zoom = float(np.clip(self.zoom * factor, 0.1, 20.0))

    def resize(self, width: int, height: int) -> None:
        self.width, self.height = max(1, int(width)), max(1, int(height))
