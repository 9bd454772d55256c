"""The live preview on Tk: one picture per camera, the posture label, optional live 3D."""

from __future__ import annotations

import tkinter as tk
from tkinter import ttk

from PIL import Image, ImageTk

from app.preview import PreviewFrame, fit_size, live_bounds
from replay.canvas3d import StickmanCanvas

CAMERA_BOX = (300, 360)
VIEW_3D = 360


class PreviewPanel(ttk.LabelFrame):
    """Shows `PreviewFrame`s; the camera labels are made when the sources are known."""

    def __init__(self, master: tk.Misc):
        super().__init__(master, text="Live preview", padding=6)
        self.posture_var = tk.StringVar(self, value="posture: –")
        ttk.Label(self, textvariable=self.posture_var, font=("TkDefaultFont", 14, "bold")).pack(
            side=tk.TOP, anchor=tk.W)
        self.row = ttk.Frame(self)
        self.row.pack(side=tk.TOP, fill=tk.BOTH, expand=True)
        self.show_3d = tk.BooleanVar(self, value=True)
        self.labels: dict[int, tk.Label] = {}
        self._photos: dict[int, ImageTk.PhotoImage] = {}
        self.stick: StickmanCanvas | None = None
        self.shown = 0

    def reset(self, sizes: list[tuple[int, int]]) -> None:
        """New take: one picture slot per camera of frame size ``sizes[cam]`` (w, h)."""
        for w in self.row.winfo_children():
            w.destroy()
        self.labels, self._photos, self.stick, self.shown = {}, {}, None, 0
        for cam, size in enumerate(sizes):
            box = fit_size(size, CAMERA_BOX)
            photo = ImageTk.PhotoImage(Image.new("RGB", box, "#202020"), master=self)
            label = tk.Label(self.row, image=photo, borderwidth=0)
            label.pack(side=tk.LEFT, padx=2, anchor=tk.N)
            self.labels[cam], self._photos[cam] = label, photo
        self.posture_var.set("posture: –")

    def show(self, pf: PreviewFrame) -> None:
        for cam, picture in pf.pictures.items():
            photo = self._photos.get(cam)
            if photo is None:
                continue
            if (photo.width(), photo.height()) != picture.size:
                photo = ImageTk.PhotoImage(picture, master=self)
                self._photos[cam] = photo
                self.labels[cam].configure(image=photo)
            else:
                photo.paste(picture)
        conf = "" if pf.posture_confidence != pf.posture_confidence else \
            f" ({pf.posture_confidence:.0%})"
        self.posture_var.set(f"posture: {pf.posture}{conf}   t = {pf.time_s:.1f} s")
        if self.show_3d.get():
            self._show_3d(pf)
        self.shown += 1

    def _show_3d(self, pf: PreviewFrame) -> None:
        if self.stick is None:
            bounds = live_bounds(pf.points_z_up)
            if bounds is None:
                return
            self.stick = StickmanCanvas(self.row, bounds, width=VIEW_3D, height=VIEW_3D)
            self.stick.canvas.pack(side=tk.LEFT, padx=2, anchor=tk.N)
        self.stick.show(pf.points_z_up)
