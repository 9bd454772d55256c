"""All-day takes: the memory (RSS) of a long realtime take of looped videos, start to end.

The two demo-like cameras of benchmarks/bench_latency.py (the pose2sim demo's cam01 and
cam02, 60 fps 1080x1920, looped by ``--loop``) read ``--realtime`` with the demo's
calibration, publishing (nobody subscribes: the writes still go out), without video (a
looped file cannot be copied, and encoding two 1080x1920 streams is not what this
measures). ``single``: one ``iaso record`` process; ``two``: two ``iaso node camera``
processes and one ``iaso node fuser`` recording. Every ``--interval-s`` it reads each
process's resident memory (``/proc/PID/status`` VmRSS) and prints it; at the end the RSS
at the start, after the first minute, at the middle and at the end, and the end's growth
over the first minute (issue #19: within 5 %). RSS moves by some tens of MB from sample to
sample (1080x1920 frames in flight, 6 MB each), so "after the first minute" is the median
of the second minute's samples and "end" the median of the last minute's (for runs
shorter than 5 minutes: of the second and the last fifth of the samples).

Run (30 minutes, the issue's soak; ``--duration-s 120`` for a check):
    GLOG_minloglevel=2 .venv/bin/python benchmarks/bench_soak.py [--duration-s 1800]
        [--mode single|two] [--interval-s 10]
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("GLOG_minloglevel", "2")
os.environ.setdefault("CYCLONEDDS_URI", "<CycloneDDS><Domain><General><Interfaces>"
                      "<NetworkInterface name=\"lo\"/></Interfaces></General></Domain>"
                      "</CycloneDDS>")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_latency import CAMERAS, looped_video  # noqa: E402

DOMAIN = 229


def rss_mb(pid: int) -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        return None
    return None


def _iaso(*args: str, log: Path) -> subprocess.Popen:
    fh = open(log, "w")  # noqa: SIM115 - the child owns it until it ends
    return subprocess.Popen([sys.executable, "-m", "iaso.cli", *args], stdout=fh,
                            stderr=subprocess.STDOUT, cwd=ROOT)


def start(mode: str, videos: list[Path], calibration: Path, tmp: Path,
          duration_s: float) -> dict[str, subprocess.Popen]:
    dom = ["--domain-id", str(DOMAIN)]
    dur = ["--duration", str(duration_s)]
    if mode == "single":
        return {"record": _iaso("record", *(a for v in videos for a in ("--source", str(v))),
                                "--calibration", str(calibration), "--out", str(tmp / "take"),
                                "--realtime", "--loop", "--no-video", "--publish", *dur, *dom,
                                log=tmp / "record.log")}
    procs = {"fuser": _iaso("node", "fuser", "--calibration", str(calibration), "--cameras",
                            ",".join(CAMERAS), "--out", str(tmp / "take"), *dom,
                            log=tmp / "fuser.log")}
    for v, name in zip(videos, CAMERAS, strict=True):
        procs[name] = _iaso("node", "camera", "--source", str(v), "--name", name, "--realtime",
                            "--loop", "--wait-fuser", "30", *dur, *dom, log=tmp / f"{name}.log")
    return procs


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration-s", type=float, default=1800.0)
    ap.add_argument("--interval-s", type=float, default=10.0)
    ap.add_argument("--mode", choices=("single", "two"), default="single")
    args = ap.parse_args()
    from calibration.importers import qualisys
    from calibration.toml_io import save_rig
    from capture.samples import fetch_demo

    demo = fetch_demo()
    videos = [looped_video(demo / "videos" / f"{c}.mp4", 500,
                           Path.home() / ".cache" / "iaso-mocap" / "bench" / "loop500" /
                           f"{c}.mp4") for c in CAMERAS]
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        cal = tmp / "demo.toml"
        save_rig(qualisys.read(demo / "calibration" / "Calib.qca.txt"), cal)
        print(f"{args.mode}: {args.duration_s:.0f} s realtime take of the looped demo pair, "
              f"RSS every {args.interval_s:.0f} s, load average before: "
              f"{os.getloadavg()[0]:.1f}", flush=True)
        t0 = time.monotonic()
        procs = start(args.mode, videos, cal, tmp, args.duration_s)
        samples: list[tuple[float, dict[str, float]]] = []
        cameras = [p for name, p in procs.items() if name != "fuser"]
        while any(p.poll() is None for p in cameras):
            time.sleep(args.interval_s)
            now = {name: rss_mb(p.pid) for name, p in procs.items() if p.poll() is None}
            now = {k: v for k, v in now.items() if v is not None}
            if now:
                samples.append((time.monotonic() - t0, now))
                print(f"  {samples[-1][0]:7.0f} s  " + "  ".join(
                    f"{k} {v:6.0f} MB" for k, v in now.items()), flush=True)
        if "fuser" in procs:
            time.sleep(2.0)
            procs["fuser"].send_signal(signal.SIGINT)
        codes = {name: p.wait(timeout=120) for name, p in procs.items()}
        info = json.loads((tmp / "take" / "session.json").read_text())
    bad = {k: c for k, c in codes.items() if c != 0}
    if bad:
        print(f"failed: {bad}")
        return 1
    print(f"take {info['status']}: {info['frames_3d']} instants over {info['duration_s']:.0f} s"
          " of media time (realtime: as long on the clock when the machine decodes in time)")
    for name in procs:
        series = [(t, s[name]) for t, s in samples if name in s]
        if len(series) < 5:
            continue
        t_end = series[-1][0]
        window = 60.0 if t_end >= 300 else t_end / 5
        ref = statistics.median(v for t, v in series if window <= t < 2 * window)
        end = statistics.median(v for t, v in series if t >= t_end - window)
        mid = series[len(series) // 2][1]
        print(f"  {name:7s} RSS start {series[0][1]:.0f} MB, after {window:.0f} s {ref:.0f} MB,"
              f" middle {mid:.0f} MB, end {end:.0f} MB (medians of {window:.0f} s windows): "
              f"end {100 * (end - ref) / ref:+.1f} % of the first (target within 5 %)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
