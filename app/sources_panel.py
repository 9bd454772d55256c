"""Choosing what to record: cameras that open, video files, and the calibration (or, for
one camera, its intrinsics and what its result can be trusted for)."""

from __future__ import annotations

import glob
import logging
import re
import threading
import tkinter as tk
from pathlib import Path
from tkinter import filedialog, ttk

from iaso.errors import UsageError
from monocular import DEFAULT_FIELD_OF_VIEW_DEG

log = logging.getLogger(__name__)
VIDEO_TYPES = [("Videos", "*.mp4 *.avi *.mov *.mkv *.webm"), ("All files", "*")]
#: What a single-camera take can and cannot be trusted for (figures of
#: scripts/evaluate_monocular.py and the single-camera tests; see README).
SINGLE_CAMERA_TRUST = (
    "One camera, no calibration needed: timings, sit/stand and the walking path are "
    "measured; joint angles are approximate (knee flexion about 15 deg RMS against four "
    "calibrated cameras); distances and speeds are at the scale of the body, about 8 % "
    "uncertain, 26 % without the camera's intrinsics (iaso calibrate intrinsics); the "
    "person's measured height, when given, sets that scale.")


def device_indices() -> list[int]:
    """Indices N of the ``/dev/videoN`` nodes present, sorted."""
    found = []
    for path in glob.glob("/dev/video*"):
        m = re.fullmatch(r"/dev/video(\d+)", path)
        if m:
            found.append(int(m.group(1)))
    return sorted(found)


def probe_cameras(indices: list[int] | None = None) -> list[int]:
    """The device indices that open with OpenCV and deliver a frame (slow: run off Tk)."""
    from iaso.sources import open_device

    ok = []
    for i in device_indices() if indices is None else indices:
        cap = open_device(i)
        try:
            if cap.isOpened() and cap.read()[0]:
                ok.append(i)
        finally:
            cap.release()
    return ok


class SourcesPanel(ttk.LabelFrame):
    """The list of ``--source`` values plus the calibration file (or single-camera mode)."""

    def __init__(self, master: tk.Misc, *, on_status=None):
        super().__init__(master, text="Sources", padding=6)
        self._specs: list[str] = []
        self.on_status = on_status or (lambda _t: None)
        self.listbox = tk.Listbox(self, height=5, width=46, exportselection=False)
        self.listbox.grid(row=0, column=0, columnspan=4, sticky="nsew")
        self.scan_button = ttk.Button(self, text="Scan cameras", command=self.scan)
        self.scan_button.grid(row=1, column=0, sticky="ew", pady=2)
        ttk.Button(self, text="Add video…", command=self._add_video_dialog).grid(
            row=1, column=1, sticky="ew", pady=2)
        ttk.Button(self, text="Remove", command=self.remove_selected).grid(
            row=1, column=2, sticky="ew", pady=2)
        self.single_var = tk.BooleanVar(self, value=True)
        ttk.Checkbutton(self, text="single camera (no calibration)", variable=self.single_var,
                        command=self._single_changed).grid(row=2, column=0, columnspan=4,
                                                           sticky="w", pady=(6, 0))
        self.calibration_var = tk.StringVar(self, value="")
        self.calibration_entry = ttk.Entry(self, textvariable=self.calibration_var, width=36,
                                           state=tk.DISABLED)
        self.calibration_entry.grid(row=3, column=0, columnspan=3, sticky="ew")
        self.calibration_button = ttk.Button(self, text="Calibration…", state=tk.DISABLED,
                                             command=self._calibration_dialog)
        self.calibration_button.grid(row=3, column=3, sticky="ew")
        self.single = ttk.Frame(self)  # one camera: its lens, and what to trust
        self.single.grid(row=4, column=0, columnspan=4, sticky="ew", pady=(4, 0))
        self.intrinsics_var = tk.StringVar(self, value="")
        ttk.Label(self.single, text="intrinsics").grid(row=0, column=0, sticky="w")
        ttk.Entry(self.single, textvariable=self.intrinsics_var, width=26).grid(
            row=0, column=1, sticky="ew")
        ttk.Button(self.single, text="Intrinsics…", command=self._intrinsics_dialog).grid(
            row=0, column=2, sticky="ew")
        self.fov_var = tk.DoubleVar(self, value=DEFAULT_FIELD_OF_VIEW_DEG)
        ttk.Label(self.single, text="else field of view (deg)").grid(row=1, column=0,
                                                                     columnspan=2, sticky="w")
        ttk.Spinbox(self.single, from_=20, to=160, increment=5, width=6,
                    textvariable=self.fov_var).grid(row=1, column=2, sticky="e")
        self.height_var = tk.StringVar(self, value="")
        ttk.Label(self.single, text="person's height (m), if measured").grid(
            row=2, column=0, columnspan=2, sticky="w")
        ttk.Entry(self.single, textvariable=self.height_var, width=6).grid(row=2, column=2,
                                                                            sticky="e")
        ttk.Label(self.single, text=SINGLE_CAMERA_TRUST, wraplength=330, justify=tk.LEFT,
                  foreground="#555").grid(row=3, column=0, columnspan=3, sticky="w",
                                          pady=(2, 0))
        self.single.columnconfigure(1, weight=1)
        self.columnconfigure(0, weight=1)
        self._scan_result: list[int] | None = None

    # -- sources --------------------------------------------------------------------------
    def specs(self) -> list[str]:
        """The sources in order, as ``--source`` values (device index or file path)."""
        return list(self._specs)

    @staticmethod
    def describe(spec: str) -> str:
        """List text: ``camera 0`` or ``cam01.mp4  (…/videos)``."""
        if spec.isdigit():
            return f"camera {spec}  (/dev/video{spec})"
        p = Path(spec)
        return f"{p.name}  (…/{p.parent.name})" if p.parent.name else p.name

    def add_spec(self, spec: str) -> None:
        """Add a device index or a video/image-folder path (skipped when already listed)."""
        spec = str(spec)
        if spec not in self._specs:
            self._specs.append(spec)
            self.listbox.insert(tk.END, self.describe(spec))

    def remove_selected(self) -> None:
        for i in reversed(self.listbox.curselection()):
            self.listbox.delete(i)
            del self._specs[i]

    def clear(self) -> None:
        self.listbox.delete(0, tk.END)
        self._specs.clear()

    def _add_video_dialog(self) -> None:
        for path in filedialog.askopenfilenames(parent=self, title="Add video files",
                                                filetypes=VIDEO_TYPES):
            self.add_spec(path)

    def scan(self) -> None:
        """Probe the cameras on a thread; the ones that open are added when it returns."""
        self.scan_button.configure(state=tk.DISABLED)
        self.on_status("scanning /dev/video* …")
        self._scan_result = None

        def work() -> None:
            self._scan_result = probe_cameras()

        threading.Thread(target=work, name="camera-scan", daemon=True).start()
        self.after(100, self._scan_poll)

    def _scan_poll(self) -> None:
        if self._scan_result is None:
            self.after(100, self._scan_poll)
            return
        for i in self._scan_result:
            self.add_spec(str(i))
        found = ", ".join(map(str, self._scan_result)) or "none"
        self.on_status(f"cameras that open: {found} (of {len(device_indices())} device nodes)")
        self.scan_button.configure(state=tk.NORMAL)

    # -- calibration ----------------------------------------------------------------------
    def set_calibration(self, path: Path | None) -> None:
        """Use ``path`` (multi-camera mode) or None (single-camera mode)."""
        self.single_var.set(path is None)
        self.calibration_var.set("" if path is None else str(path))
        self._single_changed()

    def calibration(self) -> Path | None:
        text = self.calibration_var.get().strip()
        return None if self.single_var.get() or not text else Path(text)

    def _single_changed(self) -> None:
        state = tk.DISABLED if self.single_var.get() else tk.NORMAL
        self.calibration_entry.configure(state=state)
        self.calibration_button.configure(state=state)
        if self.single_var.get():
            self.single.grid()
        else:
            self.single.grid_remove()

    def intrinsics(self) -> Path | None:
        """The single camera's intrinsics TOML, when one is chosen (and in single mode)."""
        text = self.intrinsics_var.get().strip()
        return Path(text) if self.single_var.get() and text else None

    def field_of_view_deg(self) -> float:
        """The single camera's assumed field of view (used without intrinsics)."""
        try:
            return float(self.fov_var.get())
        except (tk.TclError, ValueError) as err:
            raise UsageError("field of view: expected a number of degrees") from err

    def subject_height_m(self) -> float | None:
        """The person's measured height in single-camera mode (None: not given)."""
        text = self.height_var.get().strip().replace(",", ".")
        if not self.single_var.get() or not text:
            return None
        from monocular.stature import check_height

        try:
            value = float(text)
        except ValueError as err:
            raise UsageError(f"person's height: expected metres (e.g. 1.72), got {text!r}") \
                from err
        return check_height(value, "person's height")

    def _intrinsics_dialog(self) -> None:
        path = filedialog.askopenfilename(parent=self, title="Camera intrinsics (TOML)",
                                          filetypes=[("Intrinsics", "*.toml"), ("All", "*")])
        if path:
            self.intrinsics_var.set(path)

    def _calibration_dialog(self) -> None:
        path = filedialog.askopenfilename(parent=self, title="Calibration (TOML)",
                                          filetypes=[("Calibration", "*.toml"), ("All", "*")])
        if path:
            self.set_calibration(Path(path))
