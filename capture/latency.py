"""How long after its capture each instant reached each stage of a live take.

Stages, each measured from the capture stamp of the frame (`capture.consumer.Sample`
``t_capture_s``; an instant's is that of the frame whose stamp its messages carry):

=============  ===========================================================================
``pose``       a view left pose estimation (for a remote camera: it arrived here)
``paired``     its instant was decided by the pairing (every view it waits for is in)
``fused``      the instant's 3D and posture are done and its rows written
``published``  its position and posture were written to DDS (``--publish``)
=============  ===========================================================================

`session.json` ``quality.latency_ms`` gives median, p95 and max per stage for live takes;
the status line of ``iaso record -v`` the median of the last second. Memory is fixed (a
`capture.streaming.LogHistogram` per stage and the last values), whatever the take's length.
Each stage is written by one thread (pairing and fusion by the consumer, ``published`` by the
publisher's thread), so no lock is needed.
"""

from __future__ import annotations

import os
import statistics
from collections import deque

from capture.streaming import LogHistogram

STAGES = ("pose", "paired", "fused", "published")
RECENT = 60  # values the status line's "now" is the median of (a second at 60 fps)


class LatencyMeter:
    """Per-stage latency of a take's instants (see the module notes)."""

    def __init__(self) -> None:
        self._hist = {s: LogHistogram(0.01, 1e6) for s in STAGES}  # milliseconds
        self._recent: dict[str, deque[float]] = {s: deque(maxlen=RECENT) for s in STAGES}

    def record(self, stage: str, t_capture_s: float, t_s: float) -> None:
        """Stage ``stage`` reached at ``t_s`` by what was captured at ``t_capture_s``
        (both ``time.monotonic()`` seconds)."""
        ms = 1e3 * (t_s - t_capture_s)
        self._hist[stage].add_one(ms)
        self._recent[stage].append(ms)

    def recent_ms(self, stage: str) -> float | None:
        """Median latency of the last `RECENT` values of ``stage``; None before any."""
        values = list(self._recent[stage])
        return statistics.median(values) if values else None

    def summary(self) -> dict[str, dict[str, float | int]]:
        """``{stage: {"median", "p95", "max" (ms, 0.1 ms), "n"}}`` for the stages reached."""
        out = {}
        for stage, h in self._hist.items():
            if h.n:
                out[stage] = {"median": round(h.quantile(0.5), 1),
                              "p95": round(h.quantile(0.95), 1), "max": round(h.max, 1),
                              "n": h.n}
        return out


def process_age_s() -> float | None:
    """Seconds since this process started (from ``/proc``, 10 ms steps); None where there
    is no ``/proc``. For the start-up lines of ``iaso -v record``."""
    try:
        with open("/proc/self/stat", encoding="ascii") as f:
            start_ticks = int(f.read().rsplit(")", 1)[1].split()[19])  # field 22, starttime
        with open("/proc/uptime", encoding="ascii") as f:
            uptime_s = float(f.read().split()[0])
        return uptime_s - start_ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None


def log_startup(logger, what: str) -> None:
    """A debug line: ``start-up: <what> 1.23 s after the command``."""
    age = process_age_s()
    if age is not None:
        logger.debug("start-up: %s %.2f s after the command", what, age)
