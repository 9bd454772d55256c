"""The live status line of ``iaso record``: elapsed time, fps and drops per camera, and with
``-v`` the latency from capture, now (median of the last second) per stage."""

from __future__ import annotations

import sys
import threading
import time
from typing import TextIO

from capture.latency import STAGES
from capture.pipeline import Pipeline


class StatusLine(threading.Thread):
    """Prints `Pipeline.status` every ``interval_s`` to ``stream`` (a carriage-return line on
    a terminal, a plain line every 5 s otherwise)."""

    def __init__(self, pipe: Pipeline, stream: TextIO | None = None, interval_s: float = 0.5,
                 *, verbose: bool = False):
        super().__init__(name="status", daemon=True)
        self.pipe = pipe
        self.verbose = verbose
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.interval_s = interval_s if self.tty else 5.0
        self._done = threading.Event()
        self._t0 = time.monotonic()

    def line(self) -> str:
        cams = " | ".join(f"{c.name} {c.fps:4.1f} fps {c.drops} drop" for c in self.pipe.status())
        text = f"{time.monotonic() - self._t0:6.1f} s  {cams}"
        if self.verbose:
            now = {s: self.pipe.latency.recent_ms(s) for s in STAGES}
            if any(v is not None for v in now.values()):
                text += "  | latency " + " ".join(f"{s} {v:.0f}" for s, v in now.items()
                                                  if v is not None) + " ms"
        return text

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
