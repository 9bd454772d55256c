"""Error reporting at the GUI boundary: a status bar plus a non-modal dialog.

The dialog is a plain `Toplevel` (not `messagebox`), so the event loop, and a recording
in progress, keep running while it is open.
"""

from __future__ import annotations

import logging
import tkinter as tk
from tkinter import ttk

log = logging.getLogger(__name__)


class ErrorDialog:
    """A small window with ``title`` and ``message`` and an OK button."""

    def __init__(self, master: tk.Misc, title: str, message: str):
        self.top = tk.Toplevel(master)
        self.top.title(title)
        self.message = message
        ttk.Label(self.top, text=message, wraplength=460, justify=tk.LEFT).pack(
            padx=14, pady=(14, 8))
        self.ok = ttk.Button(self.top, text="OK", command=self.top.destroy)
        self.ok.pack(pady=(0, 12))
        self.top.bind("<Return>", lambda _e: self.top.destroy())
        self.top.transient(master.winfo_toplevel())


class StatusBar(ttk.Label):
    """One line at the bottom of the app; errors in red. A long line is cut at the window's
    edge rather than widening the window (``width=1``: the label asks for no width of its
    own); errors also open a dialog with the whole text."""

    def __init__(self, master: tk.Misc):
        super().__init__(master, anchor=tk.W, relief=tk.SUNKEN, padding=(6, 2), width=1)
        self.dialogs: list[ErrorDialog] = []

    def info(self, text: str) -> None:
        self.configure(text=text, foreground="#000000")

    def error(self, text: str, *, title: str = "iaso", dialog: bool = True) -> None:
        log.error("%s", text)
        self.configure(text=text, foreground="#b00000")
        if dialog:
            self.dialogs = [d for d in self.dialogs if d.top.winfo_exists()]
            self.dialogs.append(ErrorDialog(self, title, text))
