"""Keeping native libraries' log lines (MediaPipe, TensorFlow Lite, absl) off the terminal.

MediaPipe's C++ writes to file descriptor 2 directly, and its absl logging ignores
``GLOG_minloglevel`` (0.10.21: "All log messages before absl::InitializeLog() ...", the
XNNPACK delegate line, the feedback-manager and NORM_RECT warnings), so no environment
variable quiets it. `filtered_native_stderr` points descriptor 2 at a pipe read by one
thread, which drops lines in those libraries' formats and passes every other line on;
Python's own ``sys.stderr`` (log lines, progress bars) keeps writing to the terminal
itself. The ``iaso`` command uses it unless ``-v``.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import sys
import threading
from collections.abc import Iterator

#: A native log line: glog/absl (``W0000 00:00:1797... 1234 file.cc:114] ...``), TFLite's
#: ``INFO: Created TensorFlow Lite ...`` and absl's note about logs before its start.
NATIVE_LINE = re.compile(
    rb"^(?:[IWEF]\d{4} \d\d:\d\d:[\d.]+ +\d+ [\w./-]+:\d+\]"
    rb"|INFO: Created TensorFlow Lite"
    rb"|WARNING: All log messages before absl::InitializeLog\(\))")


def _pump(read_fd: int, write_fd: int) -> None:
    """Copy lines from ``read_fd`` to ``write_fd``, dropping native log lines, until EOF."""
    with os.fdopen(read_fd, "rb", buffering=0) as src:
        pending = b""
        while chunk := src.read(65536):
            pending += chunk
            *lines, pending = pending.split(b"\n")
            out = b"".join(line + b"\n" for line in lines if not NATIVE_LINE.match(line))
            if out:
                os.write(write_fd, out)
        if pending and not NATIVE_LINE.match(pending):
            os.write(write_fd, pending)


@contextlib.contextmanager
def filtered_native_stderr(enabled: bool = True) -> Iterator[None]:
    """Within the block, native log lines written to descriptor 2 are dropped.

    ``sys.stderr`` is a new text stream on the original terminal (so ``isatty`` and
    progress bars behave as before) and is put back afterwards, as is descriptor 2. With
    ``enabled`` False, or when ``sys.stderr`` is not descriptor 2 (a test capturing it),
    nothing changes.
    """
    try:
        on_fd_2 = sys.stderr.fileno() == 2
    except (AttributeError, OSError, ValueError):  # io.UnsupportedOperation is an OSError
        on_fd_2 = False
    if not (enabled and on_fd_2):
        yield
        return
    sys.stderr.flush()
    terminal = os.dup(2)
    read_fd, write_fd = os.pipe()
    pump = threading.Thread(target=_pump, args=(read_fd, terminal), name="native-stderr",
                            daemon=True)
    old_stderr = sys.stderr
    os.dup2(write_fd, 2)
    os.close(write_fd)
    # line-buffered: each of our lines is one write, which the pump's lines cannot split
    sys.stderr = io.TextIOWrapper(os.fdopen(os.dup(terminal), "wb"),
                                  encoding=old_stderr.encoding or "utf-8",
                                  errors="backslashreplace", line_buffering=True)
    pump.start()
    try:
        yield
    finally:
        sys.stderr.flush()
        sys.stderr.close()
        sys.stderr = old_stderr
        os.dup2(terminal, 2)  # closes the pipe's last write end: the pump sees EOF
        pump.join(timeout=5.0)
        os.close(terminal)
