"""Peak memory (RSS) of the offline commands against the take's length (issue #20 item 6).

Inputs, per length (frames per camera):

``record``    ``iaso record`` of the pose2sim demo's cam01 and cam02 (60 fps, 1088x1920, 100
              frames) looped to that length by copying their packets
              (benchmarks/bench_latency.py ``looped_video``: nothing re-encoded, full
              resolution), with the demo's calibration; video copied into the session, the
              live posture column on. The session ``process`` reads.
``process``   ``iaso process`` of that session (every frame through MediaPipe again, the
              batch 3D, the posture and angle columns)
``classify``  ``iaso classify`` (the live labeller, and again ``--offline``) into a copy
              (``--out``) of a recorded ``pose3d.csv`` looped to that length: the demo
              pair's 100 frames recorded once, their rows repeated with times shifted (a
              recorded session looped: no MediaPipe, so classify alone is quick)

Each command runs as its own process; its peak resident memory is the larger of the kernel's
high-water mark for it (``/proc/PID/status`` ``VmHWM``, read every 20 ms until it exits) and
the highest sum of ``VmRSS`` over it and its children sampled as often (``ru_maxrss`` of
``wait4`` is not used: Linux carries the forking parent's figure over ``exec``). The table
gives each length's peak and the ratio of the longest to the shortest (issue #20's target:
6,000 frames within 1.2x of 1,000 for process and classify). Memory, not speed, is measured:
other work on the machine only slows it. Looped inputs and sessions are kept under
``~/.cache/iaso-mocap/bench/memory`` unless ``--fresh``; ``--reuse`` measures process and
classify again on the sessions a former run recorded there (record is then not run).

Run (record and process put 2 x 7,000 frames through MediaPipe twice: 30 minutes and more
on two busy cores; --quick, 200 and 1,200 frames, some minutes; --only classify, a minute):
    GLOG_minloglevel=2 .venv/bin/python benchmarks/bench_memory.py [--quick]
        [--frames 1000,6000] [--only record,process,classify] [--reuse]
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

os.environ.setdefault("GLOG_minloglevel", "2")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_latency import CAMERAS, looped_video  # noqa: E402

CACHE = Path.home() / ".cache" / "iaso-mocap" / "bench" / "memory"
COMMANDS = ("record", "process", "classify", "classify --offline")
POLL_S = 0.02


def _status_kb(pid: int, field: str) -> int:
    """``field`` (``VmRSS``, ``VmHWM``) of ``/proc/PID/status`` in kB; 0 once it has gone."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith(field + ":"):
                return int(line.split()[1])
    except (OSError, ValueError):
        pass
    return 0


def _descendants(pid: int) -> list[int]:
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        try:
            tasks = list(Path(f"/proc/{p}/task").iterdir())
            kids = [int(c) for t in tasks for c in (t / "children").read_text().split()]
        except (OSError, ValueError):
            continue
        out += kids
        todo += kids
    return out


def peak_rss_mb(argv: list[str], log: Path) -> tuple[float, int, float]:
    """Run ``argv``; (peak RSS in MB, exit code, wall seconds)."""
    t0 = time.monotonic()
    with open(log, "w") as fh:
        proc = subprocess.Popen(argv, stdout=fh, stderr=subprocess.STDOUT, cwd=ROOT)
        peak = [0]
        done = threading.Event()

        def poll() -> None:
            while not done.is_set():
                kids = sum(_status_kb(k, "VmRSS") for k in _descendants(proc.pid))
                peak[0] = max(peak[0], _status_kb(proc.pid, "VmHWM"),
                              _status_kb(proc.pid, "VmRSS") + kids)
                done.wait(POLL_S)

        watcher = threading.Thread(target=poll, daemon=True)
        watcher.start()
        code = proc.wait()
        done.set()
        watcher.join()
    return peak[0] / 1024, code, time.monotonic() - t0


def iaso(*args: str) -> list[str]:
    return [sys.executable, "-m", "iaso.cli", "-q", *args]


def _runner(n: int, tmp: Path, got: dict[str, float]):
    def run(name: str, argv: list[str]) -> None:
        log = tmp / f"{name.replace(' ', '')}{n}.log"
        mb, code, wall = peak_rss_mb(argv, log)
        if code != 0:
            sys.exit(f"{name} ({n} frames) failed with exit code {code}: "
                     f"{log.read_text().strip()[-400:]}")
        print(f"  {n:6d} frames  {name:19s} {mb:7.0f} MB  ({wall:5.0f} s)", flush=True)
        got[name] = mb
    return run


def looped_rows(src: Path, n: int, out: Path) -> Path:
    """``src`` (a ``pose3d.csv``) with its rows repeated to ``n``, frame numbers and times
    continued (each repeat one frame period after the last row)."""
    with open(src, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    header, body = rows[0], [r for r in rows[1:] if r]
    f, t, u = (header.index(c) for c in ("frame", "time_s", "unix_time"))
    times = [float(r[t]) for r in body]
    period = (times[-1] - times[0]) * len(times) / max(1, len(times) - 1)
    with open(out, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(header)
        for k in range(n):
            row = list(body[k % len(body)])
            shift = (k // len(body)) * period
            row[f], row[t] = str(k), f"{float(row[t]) + shift:.10g}"
            if row[u]:
                row[u] = f"{float(row[u]) + shift:.16g}"
            w.writerow(row)
    return out


def measure(n: int, cal: Path, demo: Path, only: set[str], reuse: bool,
            tmp: Path) -> dict[str, float]:
    """Peak RSS (MB) of the record and process commands for an ``n``-frame take."""
    folder = CACHE / f"loop{n}"
    session = folder / "session"
    got: dict[str, float] = {}
    run = _runner(n, tmp, got)
    if "record" in only and not (reuse and _frames_of(session) == n):
        videos = [looped_video(demo / "videos" / f"{c}.mp4", n, folder / f"{c}.mp4")
                  for c in CAMERAS]
        shutil.rmtree(session, ignore_errors=True)
        run("record", iaso("record", "--source", str(videos[0]), "--source", str(videos[1]),
                           "--calibration", str(cal), "--out", str(session)))
    if "process" in only:
        if _frames_of(session) != n:
            sys.exit(f"{session}: no complete {n}-frame session to process (a former run's "
                     f"holds {_frames_of(session)}; measure record too)")
        run("process", iaso("process", str(session)))
    return got


def _frames_of(session: Path) -> int:
    """Instants of a recorded session (``frames_3d`` of its ``session.json``); 0 without
    one. A reused session must be of the length asked: a take stopped short is not one."""
    try:
        info = json.loads((session / "session.json").read_text())
        return int(info["frames_3d"]) if info.get("status") == "complete" else 0
    except (OSError, ValueError, KeyError, TypeError):
        return 0


def measure_classify(lengths, cal: Path, demo: Path, tmp: Path) -> dict[int, dict[str, float]]:
    """Peak RSS (MB) of ``iaso classify`` (live, offline) of a recorded ``pose3d.csv``
    looped to each of ``lengths`` rows."""
    base = CACHE / "demo_session"
    if not (base / "pose3d.csv").is_file():
        shutil.rmtree(base, ignore_errors=True)
        subprocess.run(iaso("record", *(a for c in CAMERAS for a in (
            "--source", str(demo / "videos" / f"{c}.mp4"))), "--calibration", str(cal),
            "--no-video", "--out", str(base)), check=True, cwd=ROOT,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    out: dict[int, dict[str, float]] = {}
    for n in lengths:
        got = out.setdefault(n, {})
        run = _runner(n, tmp, got)
        src = looped_rows(base / "pose3d.csv", n, tmp / f"pose3d_{n}.csv")
        for mode in ("classify", "classify --offline"):
            run(mode, iaso("classify", str(src), "--up", "+z", "--out",
                           str(tmp / f"classified{n}.csv"), *mode.split()[1:]))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", default="1000,6000",
                    help="comma-separated take lengths (frames per camera)")
    ap.add_argument("--quick", action="store_true", help="200 and 1,200 frames")
    ap.add_argument("--only", default="record,process,classify",
                    help="commands to measure (process needs record's session, or --reuse)")
    ap.add_argument("--reuse", action="store_true",
                    help="measure process/classify on the sessions recorded by a former run")
    ap.add_argument("--fresh", action="store_true", help="rebuild the looped inputs")
    args = ap.parse_args()
    from calibration.importers import qualisys
    from calibration.toml_io import save_rig
    from capture.samples import fetch_demo

    lengths = (200, 1200) if args.quick else tuple(int(x) for x in args.frames.split(","))
    only = {x.strip() for x in args.only.split(",")}
    if args.fresh:
        shutil.rmtree(CACHE, ignore_errors=True)
    demo = fetch_demo()
    table: dict[int, dict[str, float]] = {}
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        cal = tmp / "demo.toml"
        save_rig(qualisys.read(demo / "calibration" / "Calib.qca.txt"), cal)
        print(f"peak RSS by take length, load average {os.getloadavg()[0]:.1f}", flush=True)
        if "classify" in only:
            table = measure_classify(lengths, cal, demo, tmp)
        for n in lengths:
            table.setdefault(n, {}).update(measure(n, cal, demo, only, args.reuse, tmp))
    short, long = min(lengths), max(lengths)
    print(f"\n{'command':19s} " + " ".join(f"{n:>8d}" for n in lengths)
          + f"   {long}/{short}")
    for name in COMMANDS:
        if all(name in table[n] for n in lengths):
            ratio = table[long][name] / table[short][name]
            print(f"{name:19s} " + " ".join(f"{table[n][name]:6.0f}MB" for n in lengths)
                  + f"   {ratio:5.2f}x")
    print("(frames per camera; target for process and classify: within 1.20x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
