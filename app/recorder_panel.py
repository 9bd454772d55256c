"""Start/stop a take, with elapsed time, per-camera fps and drops, and the live preview."""

from __future__ import annotations

import logging
import time
import tkinter as tk
from collections.abc import Callable
from datetime import datetime
from pathlib import Path
from tkinter import ttk

from app.preview import POLL_MS, LatestInstant, render_instant
from app.preview_panel import CAMERA_BOX, PreviewPanel
from app.recording import RecordingJob
from app.sources_panel import SourcesPanel
from capture.fusion import SINGLE_UP_AXIS
from iaso.errors import IasoError, UsageError

log = logging.getLogger(__name__)


def session_name(now: datetime | None = None) -> str:
    return (now or datetime.now()).strftime("session_%Y%m%d_%H%M%S")


class RecorderPanel(ttk.LabelFrame):
    """Record controls; ``folder()`` is the recordings folder shared with the list."""

    def __init__(self, master: tk.Misc, sources: SourcesPanel, preview: PreviewPanel, *,
                 folder: Callable[[], Path], status, on_finished: Callable[[Path], None]):
        super().__init__(master, text="Recording", padding=6)
        self.sources, self.preview, self.folder = sources, preview, folder
        self.status_bar, self.on_finished = status, on_finished
        self.name_var = tk.StringVar(self, value=session_name())
        self.max_frames_var = tk.IntVar(self, value=0)
        self.realtime_var = tk.BooleanVar(self, value=False)
        self.publish_var = tk.BooleanVar(self, value=False)
        ttk.Label(self, text="name").grid(row=0, column=0, sticky="w")
        ttk.Entry(self, textvariable=self.name_var, width=26).grid(row=0, column=1, columnspan=2,
                                                                   sticky="ew")
        ttk.Label(self, text="stop after frames (0 = never)").grid(row=1, column=0, columnspan=2,
                                                                   sticky="w")
        ttk.Spinbox(self, from_=0, to=1_000_000, increment=100, width=8,
                    textvariable=self.max_frames_var).grid(row=1, column=2, sticky="e")
        ttk.Checkbutton(self, text="pace video files in real time",
                        variable=self.realtime_var).grid(row=2, column=0, columnspan=3,
                                                         sticky="w")
        ttk.Checkbutton(self, text="live 3D view", variable=preview.show_3d).grid(
            row=3, column=0, columnspan=3, sticky="w")
        ttk.Checkbutton(self, text="publish to ROS 2 (DDS topics /iaso/...)",
                        variable=self.publish_var).grid(row=4, column=0, columnspan=3,
                                                        sticky="w")
        self.button = ttk.Button(self, text="Start recording", command=self.toggle)
        self.button.grid(row=5, column=0, columnspan=3, sticky="ew", pady=6)
        self.elapsed_var = tk.StringVar(self, value="")
        ttk.Label(self, textvariable=self.elapsed_var, font=("TkDefaultFont", 12, "bold")).grid(
            row=6, column=0, columnspan=3, sticky="w")
        self.table = ttk.Treeview(self, columns=("frames", "fps", "drops"), height=4)
        for col, text, width in (("#0", "camera", 110), ("frames", "frames", 60),
                                 ("fps", "fps", 50), ("drops", "drops", 50)):
            self.table.heading(col, text=text)
            self.table.column(col, width=width, anchor=tk.E if col != "#0" else tk.W)
        self.table.grid(row=7, column=0, columnspan=3, sticky="ew")
        self.job: RecordingJob | None = None
        #: pose graphs kept loaded between takes, so "Start recording" begins at once
        self.estimators = None
        self.slot: LatestInstant | None = None
        self.last_session: Path | None = None
        self._up_axis = "+z"

    @property
    def recording(self) -> bool:
        return self.job is not None and not self.job.done

    def toggle(self) -> None:
        if self.recording:
            self.stop()
        else:
            self.start()

    def _settings(self):
        from capture.pipeline import PipelineSettings

        try:
            n = int(self.max_frames_var.get())
        except (tk.TclError, ValueError) as err:
            raise UsageError("stop after frames: expected a whole number") from err
        return PipelineSettings(realtime=bool(self.realtime_var.get()),
                                max_frames=n if n > 0 else None,
                                field_of_view_deg=self.sources.field_of_view_deg(),
                                subject_height_m=self.sources.subject_height_m())

    def start(self) -> None:
        """Start a take into ``folder()/name`` from the chosen sources."""
        try:
            specs = self.sources.specs()
            if not specs:
                raise UsageError("no sources: scan the cameras or add a video file first")
            name = self.name_var.get().strip()
            if not name or "/" in name:
                raise UsageError(f"session name {name!r}: expected a plain folder name")
            target = self.folder() / name
            self.slot = LatestInstant()
            settings = self._settings()
            self.job = RecordingJob(specs, calibration=self.sources.calibration(),
                                    folder=target, settings=settings, listeners=[self.slot],
                                    publish=bool(self.publish_var.get()),
                                    estimators=self.warm_estimators(settings.pose, len(specs)),
                                    intrinsics=self.sources.intrinsics())
        except IasoError as err:
            self.status_bar.error(str(err), title="Cannot start recording")
            return
        self.preview.reset([])
        self._sized = False
        self.job.start()
        self.button.configure(text="Stop recording")
        self.status_bar.info(f"recording into {target}")
        self.after(POLL_MS, self._poll)

    def stop(self) -> None:
        if self.job is not None:
            self.job.stop()
            self.button.configure(text="Stopping…", state=tk.DISABLED)

    def _poll(self) -> None:
        job = self.job
        if job is None:
            return
        self._show_status(job)
        if self.slot is not None:
            instant = self.slot.take()
            if instant is not None:
                self._preview(job, instant)
        if job.done:
            self._finished(job)
            return
        self.after(POLL_MS, self._poll)

    def _preview(self, job: RecordingJob, instant) -> None:
        if not self._sized and job.pipeline is not None and job.pipeline.sources:
            self.preview.reset([s.size for s in job.pipeline.sources])
            consumer = job.pipeline.consumer
            self._up_axis = consumer.info.up_axis if consumer is not None else SINGLE_UP_AXIS
            self._sized = True
        self.preview.show(render_instant(instant, self._up_axis, CAMERA_BOX))

    def _show_status(self, job: RecordingJob) -> None:
        self.elapsed_var.set(f"{job.elapsed_s:6.1f} s")
        rows = job.status()
        have = self.table.get_children()
        for k, c in enumerate(rows):
            values = (c.processed, f"{c.fps:.1f}", c.drops)
            iid = f"cam{k}"
            if iid in have:
                self.table.item(iid, text=c.name, values=values)
            else:
                self.table.insert("", tk.END, iid=iid, text=c.name, values=values)

    def _finished(self, job: RecordingJob) -> None:
        if self.estimators is not None:
            self.estimators.recycle()  # reset and warm again in the background
        self.button.configure(text="Start recording", state=tk.NORMAL)
        self.last_session = job.folder
        if job.error is not None:
            self.status_bar.error(f"recording stopped: {job.error}", title="Recording failed")
        elif job.summary is not None:
            s = job.summary
            warned = "".join(f"; {w}" for w in s.info.warnings)
            self.status_bar.info(f"saved {s.folder}: {s.frames_3d} frames in {s.wall_s:.1f} s "
                                 f"({s.status}){warned}")
        self.name_var.set(session_name())
        self.on_finished(job.folder)

    def warm_estimators(self, pose, n: int):
        """The kept pose estimators, made anew when the model or the number of cameras
        grew (`capture.pose.WarmEstimators`; they load on threads of their own)."""
        from capture.pose import WarmEstimators

        if self.estimators is None or not self.estimators.fits(pose, n):
            if self.estimators is not None:
                self.estimators.close()
            self.estimators = WarmEstimators(pose, n)
        return self.estimators

    def close_estimators(self) -> None:
        if self.estimators is not None:
            self.estimators.close()
            self.estimators = None

    def wait_stopped(self, then: Callable[[], None]) -> None:
        """Stop the take, keep Tk alive until its files are closed, then call ``then``."""
        if not self.recording:
            then()
            return
        self.stop()
        t0 = time.monotonic()

        def check() -> None:
            if self.job is None or self.job.done or time.monotonic() - t0 > 30:
                then()
            else:
                self.after(POLL_MS, check)

        self.after(POLL_MS, check)
