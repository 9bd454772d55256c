"""The 3D stickman on a Tk Canvas: items made once, only their coordinates change.

Mouse: drag with the left button to orbit, wheel (or buttons 4/5 on X11) to zoom.
Shared by the replay window and the app's live 3D view.
"""

from __future__ import annotations

import tkinter as tk

import numpy as np
import numpy.typing as npt

from replay.scene import (
    BACKGROUND,
    BONE_INDEX,
    GRID_COLOUR,
    bone_colours,
    floor_grid,
    joint_colours,
)
from replay.view3d import Bounds, OrbitView

FloatArray = npt.NDArray[np.float64]
JOINT_RADIUS_PX = 3.0
DEG_PER_PX = 0.4


class StickmanCanvas:
    """A canvas showing one pose (33, 3), Z-up, through an `OrbitView`."""

    def __init__(self, master: tk.Misc, bounds: Bounds, *, width: int = 520, height: int = 520):
        self.canvas = tk.Canvas(master, width=width, height=height, background=BACKGROUND,
                                highlightthickness=0)
        self.view = OrbitView.framing(bounds, width, height)
        self.grid = floor_grid(bounds)
        self.grid_items = [self.canvas.create_line(0, 0, 0, 0, fill=GRID_COLOUR)
                           for _ in range(len(self.grid))]
        self.bone_items = [self.canvas.create_line(0, 0, 0, 0, fill=c, width=3,
                                                   capstyle=tk.ROUND, state=tk.HIDDEN)
                           for c in bone_colours()]
        self.joint_items = [self.canvas.create_oval(0, 0, 0, 0, fill=c, outline=c,
                                                    state=tk.HIDDEN)
                            for c in joint_colours()]
        self._visible = np.zeros(len(self.bone_items) + len(self.joint_items), dtype=bool)
        self.points = np.full((len(self.joint_items), 3), np.nan)
        self._drag: tuple[int, int] | None = None
        c = self.canvas
        c.bind("<ButtonPress-1>", self._press)
        c.bind("<B1-Motion>", self._motion)
        c.bind("<ButtonRelease-1>", lambda _e: setattr(self, "_drag", None))
        c.bind("<MouseWheel>", lambda e: self.zoom(1.1 if e.delta > 0 else 1 / 1.1))
        c.bind("<Button-4>", lambda _e: self.zoom(1.1))
        c.bind("<Button-5>", lambda _e: self.zoom(1 / 1.1))
        c.bind("<Configure>", self._configure)
        self._draw_grid()

    def _press(self, event: tk.Event) -> None:
        self._drag = (event.x, event.y)

    def _motion(self, event: tk.Event) -> None:
        if self._drag is None:
            self._drag = (event.x, event.y)
            return
        dx, dy = event.x - self._drag[0], event.y - self._drag[1]
        self._drag = (event.x, event.y)
        self.orbit(-dx * DEG_PER_PX, dy * DEG_PER_PX)

    def _configure(self, event: tk.Event) -> None:
        if (event.width, event.height) != (self.view.width, self.view.height):
            self.view.resize(event.width, event.height)
            self.redraw()

    def orbit(self, d_azimuth_deg: float, d_elevation_deg: float) -> None:
        self.view.orbit(d_azimuth_deg, d_elevation_deg)
        self.redraw()

    def zoom(self, factor: float) -> None:
        self.view.zoom_by(factor)
        self.redraw()

    def _draw_grid(self) -> None:
        for item, (a, b) in zip(self.grid_items, self.view.project(self.grid), strict=True):
            self.canvas.coords(item, a[0], a[1], b[0], b[1])

    def _set_visible(self, k: int, item: int, visible: bool) -> None:
        if self._visible[k] != visible:
            self.canvas.itemconfigure(item, state=tk.NORMAL if visible else tk.HIDDEN)
            self._visible[k] = visible

    def show(self, points: FloatArray) -> None:
        """Draw ``points`` (33, 3) Z-up metres; landmarks that are NaN are hidden."""
        self.points = np.asarray(points, dtype=float)
        self.redraw(grid=False)

    def redraw(self, grid: bool = True) -> None:
        if grid:
            self._draw_grid()
        screen = self.view.project(self.points)
        ok = np.isfinite(screen).all(axis=1)
        coords = self.canvas.coords
        seg = screen[BONE_INDEX].reshape(len(BONE_INDEX), 4)
        seg_ok = ok[BONE_INDEX].all(axis=1)
        for k, item in enumerate(self.bone_items):
            if seg_ok[k]:
                coords(item, *seg[k].tolist())
            self._set_visible(k, item, bool(seg_ok[k]))
        r = JOINT_RADIUS_PX
        nb = len(self.bone_items)
        for j, item in enumerate(self.joint_items):
            if ok[j]:
                x, y = screen[j].tolist()
                coords(item, x - r, y - r, x + r, y + r)
            self._set_visible(nb + j, item, bool(ok[j]))

    def joint_centres(self) -> FloatArray:
        """Centres (33, 2) of the joint items as drawn (NaN where hidden): for tests."""
        out = np.full((len(self.joint_items), 2), np.nan)
        for j, item in enumerate(self.joint_items):
            if self.canvas.itemcget(item, "state") != tk.HIDDEN:
                x0, y0, x1, y1 = self.canvas.coords(item)
                out[j] = ((x0 + x1) / 2, (y0 + y1) / 2)
        return out
