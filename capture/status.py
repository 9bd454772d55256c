"""The live status line of ``iaso record``: elapsed time, fps and drops per camera."""

from __future__ import annotations

import sys
import threading
import time
from typing import TextIO

from capture.pipeline import Pipeline


class StatusLine(threading.Thread):
    """Prints `Pipeline.status` every ``interval_s`` to ``stream`` (a carriage-return line on
    a terminal, a plain line every 5 s otherwise)."""

    def __init__(self, pipe: Pipeline, stream: TextIO | None = None, interval_s: float = 0.5):
        super().__init__(name="status", daemon=True)
        self.pipe = pipe
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.interval_s = interval_s if self.tty else 5.0
        self._done = threading.Event()
        self._t0 = time.monotonic()

    def line(self) -> str:
        cams = " | ".join(f"{c.name} {c.fps:4.1f} fps {c.drops} drop" for c in self.pipe.status())
        return f"{time.monotonic() - self._t0:6.1f} s  {cams}"

    def run(self) -> None:
        while not self._done.wait(self.interval_s):
            text = self.line()
            if self.tty:
                self.stream.write("\r" + text + "   ")
            else:
                self.stream.write(text + "\n")
            self.stream.flush()

    def finish(self) -> None:
        self._done.set()
        self.join(timeout=2)
        if self.tty:
            self.stream.write("\n")
