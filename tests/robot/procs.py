"""Test helpers: the ``iaso`` and ``cyclonedds`` commands as child processes."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

CYCLONEDDS = str(Path(sys.executable).with_name("cyclonedds"))


def iaso(*args: str, env: dict[str, str], log: Path) -> subprocess.Popen:
    """Start ``iaso ARGS`` (stdout and stderr into ``log``)."""
    fh = open(log, "w")  # noqa: SIM115 - closed with the process by the caller's wait
    return subprocess.Popen([sys.executable, "-m", "iaso.cli", *args], env=env, stdout=fh,
                            stderr=subprocess.STDOUT, cwd=Path(__file__).resolve().parents[2])


def cyclonedds(*args: str, env: dict[str, str], timeout_s: float = 30.0) -> str:
    """Run the ``cyclonedds`` tool to completion; its output as text."""
    env = {**env, "COLUMNS": "200"}
    out = subprocess.run([CYCLONEDDS, *args, "--suppress-progress-bar", "--color", "none"],
                         env=env, capture_output=True, text=True, timeout=timeout_s)
    return out.stdout + out.stderr


def watch(proc: subprocess.Popen, topic: str, domain_id: int,
          env: dict[str, str]) -> tuple[str, str]:
    """While ``proc`` runs: ``cyclonedds subscribe TOPIC`` (restarted until the topic's type
    is discoverable) and, once it subscribed, one ``cyclonedds ls``; what each printed."""
    env = {**env, "COLUMNS": "200"}
    printed, listing = "", ""
    while proc.poll() is None:
        sub = subprocess.Popen([CYCLONEDDS, "subscribe", topic, "-i", str(domain_id), "-r",
                                "1s", "--suppress-progress-bar", "--color", "none"],
                               env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               text=True)
        time.sleep(2.0)
        if sub.poll() is None and not listing:
            listing = cyclonedds("ls", "-i", str(domain_id), "-r", "2s", env=env)
        while proc.poll() is None and sub.poll() is None:
            time.sleep(0.1)
        if sub.poll() is None:
            time.sleep(1.0)  # let the last samples arrive
            sub.terminate()
        out, _ = sub.communicate(timeout=10)
        printed += out
        if "Subscribing" in out:
            break
        time.sleep(0.5)
    return printed, listing


def wait_rows(path: Path, rows: int, proc: subprocess.Popen, timeout_s: float = 60.0) -> int:
    """Wait until the CSV ``path`` has ``rows`` data rows (or ``proc`` ended)."""
    t_end = time.monotonic() + timeout_s
    n = 0
    while time.monotonic() < t_end and proc.poll() is None:
        if path.is_file():
            n = max(0, len(path.read_text().splitlines()) - 1)
            if n >= rows:
                return n
        time.sleep(0.1)
    return n
