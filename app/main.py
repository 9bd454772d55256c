"""The iaso desktop app (``iaso app``, or the ``iaso-app`` launcher).

Tab "Record": sources, calibration, start/stop, per-camera status and the live preview.
Tab "Recordings": sessions under a folder, open in the replay, run the TUG analysis.
Capture runs on worker threads; Tk stays on the main thread and polls with ``after``.
Errors from the project (`IasoError`) are shown in the status bar and a dialog; the app
keeps running. Closing the window during a take stops it and waits for its files to close.
"""

from __future__ import annotations

import argparse
import logging
import sys
import tkinter as tk
from collections.abc import Sequence
from pathlib import Path
from tkinter import ttk

from app.dialogs import StatusBar
from app.preview_panel import PreviewPanel
from app.recorder_panel import RecorderPanel
from app.sessions_panel import SessionsPanel
from app.sources_panel import SourcesPanel
from iaso.errors import IasoError

log = logging.getLogger(__name__)
DEFAULT_FOLDER = Path("~/iaso-sessions")


class App:
    """The main window inside ``root``; ``folder`` holds the recordings."""

    def __init__(self, root: tk.Tk, folder: Path = DEFAULT_FOLDER):
        self.root = root
        root.title("iaso motion capture")
        root.minsize(900, 600)
        self.notebook = ttk.Notebook(root)
        self.notebook.pack(side=tk.TOP, fill=tk.BOTH, expand=True)
        self.status = StatusBar(root)
        self.status.pack(side=tk.BOTTOM, fill=tk.X)
        record_tab = ttk.Frame(self.notebook, padding=6)
        self.notebook.add(record_tab, text="Record")
        left = ttk.Frame(record_tab)
        left.pack(side=tk.LEFT, fill=tk.Y, anchor=tk.N)
        self.sources = SourcesPanel(left, on_status=self.status.info)
        self.sources.pack(side=tk.TOP, fill=tk.X)
        self.preview = PreviewPanel(record_tab)
        self.preview.pack(side=tk.LEFT, fill=tk.BOTH, expand=True, padx=(6, 0))
        sessions_tab = ttk.Frame(self.notebook)
        self.sessions = SessionsPanel(sessions_tab, Path(folder).expanduser(),
                                      status=self.status, open_replay=self.open_replay,
                                      busy=self._recording_into)
        self.sessions.pack(fill=tk.BOTH, expand=True)
        self.recorder = RecorderPanel(left, self.sources, self.preview,
                                      folder=self.sessions.folder, status=self.status,
                                      on_finished=self._recorded)
        self.recorder.pack(side=tk.TOP, fill=tk.X, pady=(6, 0))
        self.notebook.add(sessions_tab, text="Recordings")
        self.replays: list = []
        self.closed = False
        root.protocol("WM_DELETE_WINDOW", self.close)
        self.status.info(f"recordings folder: {self.sessions.folder()}")

    def _recording_into(self, folder: Path) -> bool:
        job = self.recorder.job
        return self.recorder.recording and job is not None and job.folder == Path(folder)

    def _recorded(self, folder: Path) -> None:
        self.sessions.select(folder)

    def open_replay(self, path: Path):
        """Open ``path`` in a replay window; on bad input report it and return None."""
        from replay.session_data import load_session
        from replay.window import ReplayWindow

        try:
            data = load_session(path)
        except IasoError as err:
            self.status.error(f"cannot replay: {err}", title="Replay")
            return None
        top = tk.Toplevel(self.root)
        try:
            win = ReplayWindow(top, data)
        except IasoError as err:
            top.destroy()
            self.status.error(f"cannot replay: {err}", title="Replay")
            return None
        if data.problems:
            self.status.error(f"{path.name}: " + "; ".join(data.problems), dialog=False)
        else:
            self.status.info(f"replaying {path}")
        self.replays.append(win)
        return win

    def close(self) -> None:
        """Stop a take in progress (its files are closed and saved), then quit."""
        if self.recorder.recording:
            self.status.info("stopping the recording and saving…")
        self.recorder.wait_stopped(self._destroy)

    def _destroy(self) -> None:
        self.closed = True
        self.recorder.close_estimators()
        for w in self.replays:
            if not w._closed:
                w.close()
        self.root.destroy()


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="iaso-app", description="iaso motion capture desktop app")
    p.add_argument("--folder", type=Path, default=DEFAULT_FOLDER,
                   help=f"recordings folder (default {DEFAULT_FOLDER})")
    p.add_argument("--source", action="append", default=[], help="preselect a source (repeat)")
    p.add_argument("--calibration", type=Path, help="preselect a calibration TOML")
    return p


def run(folder: Path, sources: Sequence[str] = (), calibration: Path | None = None) -> int:
    try:
        root = tk.Tk()
    except tk.TclError as err:
        sys.stderr.write(f"iaso-app: cannot open a window ({err})\n")
        return 2
    app = App(root, folder)
    for s in sources:
        app.sources.add_spec(s)
    if calibration is not None:
        app.sources.set_calibration(calibration)
    root.mainloop()
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``iaso-app`` launcher."""
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="iaso-app: %(message)s", force=True)
    return run(args.folder, args.source, args.calibration)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
