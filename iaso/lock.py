"""One writer per session folder: a lock file held while a take (or ``iaso process``) writes.

The lock is an advisory ``flock`` on ``session.lock`` in the folder, which the kernel releases
when its holder ends however it ends (``kill -9``, power loss, a crash), so a lock left
behind by a dead writer is never mistaken for a live one: the next writer takes it over. The
file also says who holds it (command, process id, host, start time) for the message a second
writer gets::

    sessions/take1: another take is being written into it (iaso record, pid 4242 on robot1,
    since 2025-03-01T10:02:11+00:00); choose another --out or wait for it to end

A session found ``recording`` with its lock free has no live writer: it was interrupted
(`iaso.session.read_session_info` marks it so).
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

from iaso.errors import RecordingError, UsageError

LOCK_FILE = "session.lock"
_ATTEMPTS = 5


def _flock(fd: int, exclusive_now: bool) -> bool:
    """Try to lock ``fd`` exclusively without waiting; False when another holds it."""
    import fcntl

    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    if not exclusive_now:
        fcntl.flock(fd, fcntl.LOCK_UN)
    return True


def holder(folder: str | os.PathLike[str]) -> dict | None:
    """Who holds ``folder``'s lock (``command``, ``pid``, ``host``, ``since``), or None when
    nobody does (no lock file, or one left by a writer that is gone)."""
    path = Path(folder) / LOCK_FILE
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return None
    try:
        if _flock(fd, exclusive_now=False):
            return None
        try:
            return json.loads(os.read(fd, 4096) or b"{}")
        except ValueError:
            return {}
    finally:
        os.close(fd)


def describe(who: dict | None) -> str:
    """``iaso record, pid 4242 on robot1, since 2025-03-01T10:02:11+00:00``."""
    who = who or {}
    parts = [who.get("command") or "another iaso command"]
    if who.get("pid"):
        parts.append(f"pid {who['pid']}" + (f" on {who['host']}" if who.get("host") else ""))
    if who.get("since"):
        parts.append(f"since {who['since']}")
    return ", ".join(parts)


class SessionLock:
    """Hold ``folder``'s lock (a context manager); `UsageError` naming the holder when
    another live writer has it (the folder is taken), `RecordingError` when the lock file
    cannot be made. ``what`` says what is written, for the holder's record."""

    def __init__(self, folder: str | os.PathLike[str], what: str | None = None):
        self.folder = Path(folder)
        self.what = what or " ".join(["iaso", *sys.argv[1:2]])
        self._fd: int | None = None

    @property
    def path(self) -> Path:
        return self.folder / LOCK_FILE

    def acquire(self) -> SessionLock:
        for _ in range(_ATTEMPTS):
            fd = self._try_lock()
            if fd is not None:
                break
            time.sleep(0.02)  # a reader checking for a live writer holds it for a moment
        else:
            raise UsageError(f"{self.folder}: another take is being written into it "
                             f"({describe(holder(self.folder))}); choose another --out or "
                             "wait for it to end")
        record = {"command": self.what, "pid": os.getpid(), "host": socket.gethostname(),
                  "since": datetime.now(timezone.utc).isoformat(timespec="seconds"),
                  "since_unix": time.time()}
        os.ftruncate(fd, 0)
        os.pwrite(fd, json.dumps(record).encode(), 0)
        self._fd = fd
        return self

    def _try_lock(self) -> int | None:
        """The locked descriptor of the lock file, or None when a live writer holds it."""
        while True:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o600)
            except OSError as err:
                raise RecordingError(f"{self.folder}: cannot create {LOCK_FILE} "
                                     f"({err.strerror})") from err
            if not _flock(fd, exclusive_now=True):
                os.close(fd)
                return None
            try:  # a writer ending removed the file after we opened it: lock the new one
                if os.stat(self.path).st_ino == os.fstat(fd).st_ino:
                    return fd
            except FileNotFoundError:
                pass
            os.close(fd)

    def release(self) -> None:
        """Remove the lock file and let go (the file goes first, so nobody waits on it)."""
        if self._fd is None:
            return
        # a read-only or vanished folder keeps the file: the kernel lock goes with the fd
        with contextlib.suppress(OSError):
            self.path.unlink(missing_ok=True)
        os.close(self._fd)
        self._fd = None

    @property
    def held(self) -> bool:
        return self._fd is not None

    def __enter__(self) -> SessionLock:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()
