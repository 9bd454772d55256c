"""The replay window: 3D stickman, camera videos with 2D skeletons, controls, TUG timeline.

Keyboard: space play/pause, Left/Right step one frame, Home/End first/last frame.
Everything runs on the Tk thread; playback is an ``after`` loop driven by wall time.
"""

from __future__ import annotations

import logging
import time
import tkinter as tk
from tkinter import ttk

from PIL import Image, ImageTk

from iaso.errors import IasoError
from replay.angles_text import angle_lines
from replay.canvas3d import StickmanCanvas
from replay.render_pil import camera_panel
from replay.scene import phase_colour
from replay.session_data import ReplayData
from replay.timeline import SPEEDS, Timeline, phase_spans, span_at
from replay.videos import VideoFrames
from replay.view3d import Bounds

log = logging.getLogger(__name__)
TICK_MS = 15
VIDEO_H = 420
MAX_VIDEO_W = 1000
TIMELINE_H = 22


class ReplayWindow:
    """Replay of ``data`` inside ``master`` (a `tk.Tk` or `tk.Toplevel`, which it titles)."""

    def __init__(self, master: tk.Misc, data: ReplayData, *, size_3d: int = 520,
                 video_height: int = VIDEO_H):
        self.master, self.data = master, data
        self.timeline = Timeline(data.time_s)
        self.spans = phase_spans(data.phases or [], data.time_s)
        self._closed = False
        self._after: str | None = None
        self._slider_busy = False
        self._camera_job: str | None = None
        self._camera_index = 0
        master.title(f"iaso replay: {data.source}")
        body = ttk.Frame(master)
        body.pack(side=tk.TOP, fill=tk.BOTH, expand=True)
        self.stick = StickmanCanvas(body, Bounds.of(data.points), width=size_3d, height=size_3d)
        self.stick.canvas.pack(side=tk.LEFT, fill=tk.BOTH, expand=True)
        # The current joint angles beside the stickman (docs/angles.md).
        self.angles_label = tk.Label(body, font="TkFixedFont", justify=tk.LEFT,
                                     anchor=tk.NW, background="#ffffff", padx=6, pady=6)
        if data.angles is not None:
            self.angles_label.pack(side=tk.LEFT, anchor=tk.N, fill=tk.Y)
        self.videos: list[VideoFrames | None] = []
        self.camera_labels: list[tk.Label] = []
        self._photos: list[ImageTk.PhotoImage] = []
        self._panel_sizes: list[tuple[int, int]] = []
        aspects = [c.size[0] / max(1, c.size[1]) for c in data.cameras]
        # Landscape or many cameras: lower the pictures so they fit beside the 3D view.
        video_height = min(video_height, round(MAX_VIDEO_W / max(1e-6, sum(aspects) or 1)))
        for cam, aspect in zip(data.cameras, aspects, strict=True):
            box = (max(2, round(video_height * aspect)), video_height)
            self._panel_sizes.append(box)
            self.videos.append(self._open_video(cam.video_path, box))
            photo = ImageTk.PhotoImage(Image.new("RGB", box, "#202020"), master=master)
            label = tk.Label(body, image=photo, borderwidth=0)
            label.pack(side=tk.LEFT, anchor=tk.N, padx=2)
            self._photos.append(photo)
            self.camera_labels.append(label)
        self._build_controls(master)
        self._bind_keys(master)
        self.show(0)
        self._last_tick = time.monotonic()
        self._after = master.after(TICK_MS, self._tick)

    def _open_video(self, path, box) -> VideoFrames | None:
        if path is None:
            return None
        try:
            return VideoFrames(path, box)
        except IasoError as err:
            self.data.problems.append(str(err))
            return None

    def _build_controls(self, master: tk.Misc) -> None:
        self.timeline_canvas = tk.Canvas(master, height=TIMELINE_H, background="#f4f4f4",
                                         highlightthickness=0)
        self.timeline_canvas.pack(side=tk.TOP, fill=tk.X, padx=6, pady=(4, 0))
        self.timeline_canvas.bind("<Configure>", lambda _e: self._draw_timeline())
        self.timeline_canvas.bind("<ButtonPress-1>", self._timeline_click)
        self.timeline_canvas.bind("<B1-Motion>", self._timeline_click)
        if self.spans:
            legend = ttk.Frame(master)
            legend.pack(side=tk.TOP, fill=tk.X, padx=6)
            for name in dict.fromkeys(s.phase for s in self.spans):
                tk.Label(legend, text="  ", background=phase_colour(name)).pack(side=tk.LEFT)
                ttk.Label(legend, text=name.replace("_", " ")).pack(side=tk.LEFT, padx=(2, 10))
        self.slider = tk.Scale(master, from_=0, to=len(self.timeline) - 1, orient=tk.HORIZONTAL,
                               showvalue=False, command=self._slider_moved)
        self.slider.pack(side=tk.TOP, fill=tk.X, padx=6)
        bar = ttk.Frame(master)
        bar.pack(side=tk.TOP, fill=tk.X, padx=6, pady=4)
        buttons = (("|<", self.home), ("< 1", lambda: self.step(-1)), ("Play", self.toggle),
                   ("1 >", lambda: self.step(1)), (">|", self.end))
        self.buttons = {}
        for text, cmd in buttons:
            b = ttk.Button(bar, text=text, width=5, command=cmd, takefocus=False)
            b.pack(side=tk.LEFT, padx=1)
            self.buttons[text] = b
        ttk.Label(bar, text="speed").pack(side=tk.LEFT, padx=(10, 2))
        self.speed_var = tk.StringVar(master, value="1x")
        speed = ttk.Combobox(bar, textvariable=self.speed_var, width=5, state="readonly",
                             values=[f"{s:g}x" for s in SPEEDS])
        speed.bind("<<ComboboxSelected>>", lambda _e: self.set_speed(
            float(self.speed_var.get().rstrip("x"))))
        speed.pack(side=tk.LEFT)
        self.time_label = ttk.Label(bar, width=28)
        self.time_label.pack(side=tk.LEFT, padx=10)
        self.posture_label = ttk.Label(bar, width=24, font=("TkDefaultFont", 11, "bold"))
        self.posture_label.pack(side=tk.LEFT)
        self.status = ttk.Label(master, foreground="#a04000", wraplength=900, justify=tk.LEFT,
                                text="\n".join(self.data.problems))
        self.status.pack(side=tk.TOP, fill=tk.X, padx=6, pady=(0, 4))

    def _bind_keys(self, master: tk.Misc) -> None:
        master.bind("<space>", lambda _e: self.toggle())
        master.bind("<Left>", lambda _e: self.step(-1))
        master.bind("<Right>", lambda _e: self.step(1))
        master.bind("<Home>", lambda _e: self.home())
        master.bind("<End>", lambda _e: self.end())
        master.protocol("WM_DELETE_WINDOW", self.close)

    # -- commands -------------------------------------------------------------------------
    def step(self, n: int) -> int:
        return self.show(self.timeline.step(n))

    def home(self) -> int:
        return self.show(self.timeline.home())

    def end(self) -> int:
        return self.show(self.timeline.end())

    def seek_frame(self, index: int) -> int:
        return self.show(self.timeline.seek_frame(index))

    def seek_time(self, t_s: float) -> int:
        return self.show(self.timeline.seek_time(t_s))

    def toggle(self) -> bool:
        playing = self.timeline.toggle()
        self._last_tick = time.monotonic()
        self.buttons["Play"].configure(text="Pause" if playing else "Play")
        return playing

    def set_speed(self, speed: float) -> None:
        self.timeline.speed = speed
        self.speed_var.set(f"{self.timeline.speed:g}x")

    # -- drawing --------------------------------------------------------------------------
    def show(self, index: int) -> int:
        """Draw frame ``index`` everywhere (3D, videos, labels, slider, timeline cursor)."""
        d = self.data
        self.stick.show(d.points[index])
        if d.angles is not None:
            self.angles_label.configure(text="\n".join(angle_lines(d.angles[index])))
        # Pictures follow at idle time, for the newest index only: a seek in a video costs
        # up to a keyframe interval of decoding, and the slider must not queue them up.
        self._camera_index = index
        if self._camera_job is None and d.cameras:
            self._camera_job = self.master.after_idle(self._show_cameras)
        posture = d.posture[index] if d.posture else ""
        span = span_at(self.spans, index)
        self.time_label.configure(text=f"frame {int(d.frame[index])} / {int(d.frame[-1])}   "
                                       f"{d.time_s[index]:7.2f} s")
        self.posture_label.configure(
            text=(f"posture: {posture or 'unknown'}" if d.posture else "")
            + (f"   {span.phase}" if span else ""))
        self._slider_busy = True
        self.slider.set(index)
        self._slider_busy = False
        self._draw_cursor()
        return index

    def _show_cameras(self) -> None:
        self._camera_job = None
        for k, cam in enumerate(self.data.cameras):
            self._show_camera(k, cam, self._camera_index)

    def _show_camera(self, k: int, cam, index: int) -> None:
        row = int(cam.frame_map[index])
        video = self.videos[k]
        frame = video.get(row) if video is not None and row >= 0 else None
        kp = cam.keypoints[row] if cam.keypoints is not None and 0 <= row < len(
            cam.keypoints) else None
        panel = camera_panel(frame, self._panel_sizes[k], kp,
                             video.scale if video else 1.0, cam.problem or "no frame")
        self._photos[k].paste(panel)

    def _x_of(self, index: int) -> float:
        w = max(1, self.timeline_canvas.winfo_width())
        return w * index / max(1, len(self.timeline) - 1)

    def _draw_timeline(self) -> None:
        c = self.timeline_canvas
        c.delete("phase")
        for s in self.spans:
            c.create_rectangle(self._x_of(s.start), 0, self._x_of(s.end + 1), TIMELINE_H,
                               fill=phase_colour(s.phase), outline="", tags=("phase",))
        c.tag_lower("phase")
        self._draw_cursor()

    def _draw_cursor(self) -> None:
        c = self.timeline_canvas
        x = self._x_of(self.timeline.index)
        if not c.find_withtag("cursor"):
            c.create_line(x, 0, x, TIMELINE_H, width=2, tags=("cursor",))
        c.coords("cursor", x, 0, x, TIMELINE_H)

    def _timeline_click(self, event: tk.Event) -> None:
        w = max(1, self.timeline_canvas.winfo_width())
        self.seek_frame(round(event.x / w * (len(self.timeline) - 1)))

    def _slider_moved(self, value: str) -> None:
        # Tk calls this at idle time also after our own slider.set(): skip the echo.
        index = int(float(value))
        if not self._slider_busy and index != self.timeline.index:
            self.seek_frame(index)

    def _tick(self) -> None:
        if self._closed:
            return
        now = time.monotonic()
        if self.timeline.playing:
            before = self.timeline.index
            after = self.timeline.advance(now - self._last_tick)
            if after != before:
                self.show(after)
            if not self.timeline.playing:
                self.buttons["Play"].configure(text="Play")
        self._last_tick = now
        self._after = self.master.after(TICK_MS, self._tick)

    def close(self) -> None:
        """Stop playback, release the videos and destroy the window."""
        if self._closed:
            return
        self._closed = True
        for job in (self._after, self._camera_job):
            if job is not None:
                self.master.after_cancel(job)
        for v in self.videos:
            if v is not None:
                v.close()
        self.master.destroy()
