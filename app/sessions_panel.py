"""The recordings under a folder: open one in the replay, or run the TUG analysis on it."""

from __future__ import annotations

import argparse
import importlib.util
import logging
import threading
import tkinter as tk
from collections.abc import Callable
from pathlib import Path
from tkinter import filedialog, ttk

from iaso.errors import IasoError
from iaso.session import SESSION_FILE, read_session_info

log = logging.getLogger(__name__)
COLUMNS = (("start", "started", 150), ("mode", "mode", 60), ("cams", "cameras", 60),
           ("frames", "frames", 60), ("duration", "duration", 70), ("status", "status", 140),
           ("tug", "TUG", 50))


def analysis_available() -> bool:
    """True when the TUG analysis package is installed in this build."""
    try:
        return importlib.util.find_spec("analysis.tug") is not None
    except ModuleNotFoundError:
        return False


def list_sessions(folder: Path) -> list[tuple[Path, tuple[str, ...]]]:
    """Session folders directly under ``folder`` (newest first) with their table row; a
    folder whose ``session.json`` is unreadable is listed with the problem as its status."""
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
            rows.append((sub, ("", "", "", "", "", f"unreadable: {err}", tug)))
            continue
        rows.append((sub, (info.start_iso.replace("T", " ")[:19], info.mode,
                           str(len(info.sources)), str(info.frames_3d),
                           f"{info.duration_s:.1f} s", info.status, tug)))
    return rows


class SessionsPanel(ttk.Frame):
    """Folder chooser, the table of sessions, and the Open replay / Analyse buttons."""

    def __init__(self, master: tk.Misc, folder: Path, *, status,
                 open_replay: Callable[[Path], None]):
        super().__init__(master, padding=6)
        self.status_bar, self.open_replay = status, open_replay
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
        self.table.column("#0", width=200)
        for col, text, width in COLUMNS:
            self.table.heading(col, text=text)
            self.table.column(col, width=width)
        self.table.pack(side=tk.TOP, fill=tk.BOTH, expand=True, pady=4)
        self.table.bind("<Double-1>", lambda _e: self.open_selected())
        bar = ttk.Frame(self)
        bar.pack(side=tk.TOP, fill=tk.X)
        self.open_button = ttk.Button(bar, text="Open replay", command=self.open_selected)
        self.open_button.pack(side=tk.LEFT)
        self.analyse_button = ttk.Button(bar, text="Analyse (TUG)", command=self.analyse_selected)
        self.analyse_button.pack(side=tk.LEFT, padx=4)
        self.analyse_note = ttk.Label(bar, foreground="#606060")
        self.analyse_note.pack(side=tk.LEFT, padx=4)
        if not analysis_available():
            self.analyse_button.configure(state=tk.DISABLED)
            self.analyse_note.configure(text="TUG analysis is not installed in this build")
        self._paths: dict[str, Path] = {}
        self._analysis: dict[Path, IasoError | str | None] = {}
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

    def analyse_selected(self) -> None:
        """Run the TUG analysis (``iaso tug SESSION --out SESSION``) on a thread."""
        path = self.selected()
        if path is None:
            self.status_bar.error("select a recording first", dialog=False)
            return
        self._analysis[path] = "running"
        self.analyse_button.configure(state=tk.DISABLED)
        self.status_bar.info(f"analysing {path} …")
        threading.Thread(target=self._analyse, args=(path,), name="tug", daemon=True).start()
        self.after(100, self._analysis_poll, path)

    def _analyse(self, path: Path) -> None:
        from analysis.cli import run_tug

        try:
            run_tug(argparse.Namespace(input=str(path), up=None, fps=None, out=path, pdf=False))
            self._analysis[path] = None
        except IasoError as err:
            self._analysis[path] = err
        except Exception as err:  # report it, keep the app alive
            log.exception("TUG analysis failed")
            self._analysis[path] = IasoError(f"{path}: TUG analysis failed ({err!r})")

    def _analysis_poll(self, path: Path) -> None:
        result = self._analysis.get(path)
        if result == "running":
            self.after(100, self._analysis_poll, path)
            return
        self.analyse_button.configure(state=tk.NORMAL)
        if isinstance(result, IasoError):
            self.status_bar.error(str(result), title="TUG analysis")
        else:
            self.status_bar.info(f"TUG analysis written to {path} (tug.json, report.html)")
        self.refresh(select=path)
