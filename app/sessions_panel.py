"""The recordings under a folder: open one in the replay, re-process it offline (``iaso
process``, with the full or the heavy pose model), run the TUG analysis on it, or export its
videos with the faces blurred for sharing (``iaso export video --blur-faces``, into the
folder `shared_folder` names beside the session)."""

from __future__ import annotations

import argparse
import importlib.util
import logging
import threading
import tkinter as tk
from collections.abc import Callable
from pathlib import Path
from tkinter import filedialog, ttk

from capture.pose_models import MODELS, is_installed
from iaso.errors import IasoError
from iaso.session import SESSION_FILE, read_session_info

log = logging.getLogger(__name__)
COLUMNS = (("start", "started", 150), ("mode", "mode", 60), ("cams", "cameras", 65),
           ("frames", "frames", 60), ("duration", "duration", 70), ("status", "status", 140),
           ("processed", "processed", 75), ("tug", "TUG", 45))


def shared_folder(session: Path) -> Path:
    """Where the app writes a session's videos with faces blurred: beside the session (not
    inside it, where a new take over the old would find them)."""
    return session.parent / f"{session.name}_faces_blurred"


def analysis_available() -> bool:
    """True when the TUG analysis package is installed in this build."""
    try:
        return importlib.util.find_spec("analysis.tug") is not None
    except ModuleNotFoundError:
        return False


def list_sessions(folder: Path) -> list[tuple[Path, tuple[str, ...]]]:
    """Session folders directly under ``folder`` (newest first) with their table row (the
    ``processed`` column: the pose model of the last ``iaso process``, empty when never
    processed); a folder whose ``session.json`` is unreadable is listed with the problem as
    its status."""
    rows = []
    if not folder.is_dir():
        return rows
    for sub in sorted(folder.iterdir(), reverse=True):
        if not (sub / SESSION_FILE).is_file():
            continue
        tug = "yes" if (sub / "tug_phases.csv").is_file() else ""
        try:
            info = read_session_info(sub)
        except IasoError as err:
            rows.append((sub, ("", "", "", "", "", f"unreadable: {err}", "", tug)))
            continue
        processed = (info.quality or {}).get("processed")
        model = str(processed.get("pose_model", "yes")) if isinstance(processed, dict) else ""
        rows.append((sub, (info.start_iso.replace("T", " ")[:19], info.mode,
                           str(len(info.sources)), str(info.frames_3d),
                           f"{info.duration_s:.1f} s", info.status, model, tug)))
    return rows


class SessionsPanel(ttk.Frame):
    """Folder chooser, the table of sessions, and the Open replay / Process offline /
    Analyse buttons. ``busy(path)`` tells whether a take is being recorded into ``path``
    (that one is not re-processed)."""

    def __init__(self, master: tk.Misc, folder: Path, *, status,
                 open_replay: Callable[[Path], None],
                 busy: Callable[[Path], bool] = lambda _path: False):
        super().__init__(master, padding=6)
        self.status_bar, self.open_replay, self.busy = status, open_replay, busy
        self.folder_var = tk.StringVar(self, value=str(folder))
        top = ttk.Frame(self)
        top.pack(side=tk.TOP, fill=tk.X)
        ttk.Label(top, text="recordings folder").pack(side=tk.LEFT)
        ttk.Entry(top, textvariable=self.folder_var, width=50).pack(side=tk.LEFT, padx=4,
                                                                    fill=tk.X, expand=True)
        ttk.Button(top, text="Choose…", command=self._choose).pack(side=tk.LEFT)
        ttk.Button(top, text="Refresh", command=self.refresh).pack(side=tk.LEFT, padx=4)
        self.table = ttk.Treeview(self, columns=[c for c, _, _ in COLUMNS], height=8,
                                  selectmode="browse")
        self.table.heading("#0", text="session")
        self.table.column("#0", width=160)
        for col, text, width in COLUMNS:
            self.table.heading(col, text=text)
            self.table.column(col, width=width)
        self.table.pack(side=tk.TOP, fill=tk.BOTH, expand=True, pady=4)
        self.table.bind("<Double-1>", lambda _e: self.open_selected())
        bar = ttk.Frame(self)
        bar.pack(side=tk.TOP, fill=tk.X)
        self.open_button = ttk.Button(bar, text="Open replay", command=self.open_selected)
        self.open_button.pack(side=tk.LEFT)
        self.process_button = ttk.Button(bar, text="Process offline",
                                         command=self.process_selected)
        self.process_button.pack(side=tk.LEFT, padx=(12, 2))
        self.model_var = tk.StringVar(self, value="heavy" if is_installed("heavy") else "full")
        ttk.Label(bar, text="pose model").pack(side=tk.LEFT)
        self.model_box = ttk.Combobox(bar, textvariable=self.model_var, values=tuple(MODELS),
                                      width=6, state="readonly")
        self.model_box.pack(side=tk.LEFT, padx=(2, 12))
        self.analyse_button = ttk.Button(bar, text="Analyse (TUG)", command=self.analyse_selected)
        self.analyse_button.pack(side=tk.LEFT, padx=4)
        self.analyse_note = ttk.Label(bar, foreground="#606060")
        self.analyse_note.pack(side=tk.LEFT, padx=4)
        self.share_button = ttk.Button(bar, text="Export for sharing (faces blurred)",
                                       command=self.share_selected)
        self.share_button.pack(side=tk.LEFT, padx=4)
        if not analysis_available():
            self.analyse_button.configure(state=tk.DISABLED)
            self.analyse_note.configure(text="TUG analysis is not installed in this build")
        self._paths: dict[str, Path] = {}
        self.refresh()

    def folder(self) -> Path:
        return Path(self.folder_var.get()).expanduser()

    def _choose(self) -> None:
        path = filedialog.askdirectory(parent=self, initialdir=str(self.folder()),
                                       title="Recordings folder")
        if path:
            self.folder_var.set(path)
            self.refresh()

    def refresh(self, select: Path | None = None) -> None:
        self.table.delete(*self.table.get_children())
        self._paths = {}
        for path, values in list_sessions(self.folder()):
            iid = self.table.insert("", tk.END, text=path.name, values=values)
            self._paths[iid] = path
            if select is not None and path == Path(select):
                self.table.selection_set(iid)
                self.table.see(iid)

    def selected(self) -> Path | None:
        sel = self.table.selection()
        return self._paths.get(sel[0]) if sel else None

    def select(self, path: Path) -> None:
        self.refresh(select=path)

    def open_selected(self) -> None:
        path = self.selected()
        if path is None:
            self.status_bar.error("select a recording first", dialog=False)
            return
        self.open_replay(path)

    def _selected_not_recording(self, title: str):
        """The selected session, or None (said in the status bar) when nothing is selected
        or it is still being recorded (``title``: the action, for the message)."""
        path = self.selected()
        if path is None:
            self.status_bar.error("select a recording first", dialog=False)
            return None
        if self.busy(path):
            self.status_bar.error(f"{path}: still being recorded; stop the take first",
                                  title=title)
            return None
        return path

    def process_selected(self) -> None:
        """Re-process the selected session offline (``iaso process SESSION --pose-model
        MODEL``) on a thread: every frame of its videos through MediaPipe again, batch
        triangulation, gap filling, smoothing; the table and the replay then show it."""
        path = self._selected_not_recording("Process offline")
        if path is None:
            return
        model = self.model_var.get()

        def job() -> str:
            from capture.process import process_session

            result = process_session(path, pose_model=model)
            return f"{result} (pose model {model})"

        self._in_background(path, self.process_button, f"processing with the {model} model",
                            "Process offline", job)

    def analyse_selected(self) -> None:
        """Run the TUG analysis (``iaso tug SESSION --out SESSION``) on a thread."""
        path = self.selected()
        if path is None:
            self.status_bar.error("select a recording first", dialog=False)
            return

        def job() -> str:
            from analysis.cli import run_tug

            run_tug(argparse.Namespace(input=str(path), up=None, fps=None, out=path, pdf=False))
            return f"TUG analysis written to {path} (tug.json, report.html)"

        self._in_background(path, self.analyse_button, "analysing", "TUG analysis", job)

    def share_selected(self) -> None:
        """Write the selected session's videos with the faces blurred (``iaso export video
        SESSION --out SESSION_faces_blurred --blur-faces``) on a thread."""
        path = self._selected_not_recording("Export for sharing")
        if path is None:
            return

        def job() -> str:
            from replay.blurred import export_blurred

            done = export_blurred(path, shared_folder(path))
            hidden = sum(v.found["unknown"] for v in done)
            note = f" ({hidden} frames with no face known near were blurred whole)" \
                if hidden else ""
            return f"faces blurred: {len(done)} videos in {shared_folder(path)}{note}"

        self._in_background(path, self.share_button, "blurring the faces of",
                            "Export for sharing", job)

    def _in_background(self, path: Path, button: ttk.Button, doing: str, title: str,
                       job: Callable[[], str]) -> None:
        """Run ``job`` on a thread with ``button`` disabled; its message, or its error in a
        dialog titled ``title``, goes to the status bar once it ends."""
        button.configure(state=tk.DISABLED)
        self.status_bar.info(f"{doing} {path} …")
        outcome: dict[str, object] = {}

        def work() -> None:
            try:
                outcome["done"] = job()
            except IasoError as err:
                outcome["error"] = err
            except Exception as err:  # report it, keep the app alive
                log.exception("%s failed", title)
                outcome["error"] = IasoError(f"{path}: {title} failed ({err!r})")

        threading.Thread(target=work, name=title, daemon=True).start()
        self.after(100, self._poll, path, button, title, outcome)

    def _poll(self, path: Path, button: ttk.Button, title: str, outcome: dict) -> None:
        if not outcome:
            self.after(100, self._poll, path, button, title, outcome)
            return
        button.configure(state=tk.NORMAL)
        if "error" in outcome:
            self.status_bar.error(str(outcome["error"]), title=title)
        else:
            self.status_bar.info(str(outcome["done"]))
        self.refresh(select=path)
