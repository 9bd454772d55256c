"""Frame-to-topic latency of a live two-camera take, as an independent subscriber sees it.

Input as issue #19 measured it: the pose2sim demo's cam01 and cam02 (60 fps, 1080x1920)
looped to ``--frames`` frames each (their packets copied five times over, nothing
re-encoded), read ``--realtime`` as if they were live cameras, with the demo's Qualisys
calibration. A subscriber in another process (plain Cyclone DDS with ROS 2's default QoS, a
wait set, as a ROS 2 node would) takes ``/iaso/position`` and measures each message's
arrival against its stamp (the capture time of the instant's frame).

Modes, in the same run:
  single  ``iaso record --realtime --publish`` (one process, the product's design)
  two     two ``iaso node camera --realtime`` processes and one ``iaso node fuser``
``--busy`` adds one CPU-bound process (``while True: pass``) beside every take.

Before each run's takes it measures the machine: MediaPipe alone on frames of the two videos
held in memory, one graph per camera on two threads at once (ms a frame, the median), since
this machine's speed drifts from hour to hour (20 to 39 ms a frame on one day) and the
latency follows it. Per take it prints the subscriber's median / p95 / max latency, the frames each
camera estimated (rows of ``pose2d_camN.csv``), the per-stage figures of ``session.json``
``quality.latency_ms`` (capture stamp -> left pose estimation, paired, fused, published;
for ``two``, "pose" is the view's arrival at the fuser), the start-up time (command to
first instant) when the take has them, and the share of the machine's CPU time its host took
during the take (steal time in ``/proc/stat``: a virtual machine's neighbours). The
two-process mode's camera nodes start playing together `TWO_START_S` after the command
(``--start-at``), so its start-up time is that.

Run (a quiet machine for figures to quote):
    GLOG_minloglevel=2 .venv/bin/python benchmarks/bench_latency.py [--runs 5] [--busy]
        [--mode single|two|both] [--frames 500]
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
LOOPBACK = ("<CycloneDDS><Domain><General><Interfaces><NetworkInterface name=\"lo\"/>"
            "</Interfaces></General></Domain></CycloneDDS>")
os.environ.setdefault("CYCLONEDDS_URI", LOOPBACK)
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

DOMAIN = 230
CAMERAS = ("cam01", "cam02")
#: The two-process mode's camera nodes start playing their files together, this long after
#: the command (`iaso node camera --start-at`; their start-up takes 2-3 s here). Started on
#: their own, the node ready last began up to a second late, and since files pair on media
#: time every instant waited that long for its view.
TWO_START_S = 5.0


def looped_video(src: Path, frames: int, out: Path) -> Path:
    """``src`` repeated to ``frames`` frames by copying its packets with shifted times (each
    copy starts on the file's first, key frame, so it decodes like the original)."""
    import av

    if out.is_file():
        return out
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp.mp4")
    with av.open(str(src)) as inp, av.open(str(tmp), "w") as dst:
        s_in = inp.streams.video[0]
        s_out = dst.add_stream_from_template(s_in)
        packets = [p for p in inp.demux(s_in) if p.size]
        n = len(packets)
        step = round(1 / (float(s_in.average_rate) * s_in.time_base))  # ticks per frame
        for k in range(frames):
            p = packets[k % n]
            shift = (k // n) * n * step
            p.pts, p.dts = p.pts + shift, p.dts + shift
            p.stream = s_out
            dst.mux(p)
            p.pts, p.dts = p.pts - shift, p.dts - shift
    tmp.replace(out)
    return out


def subscriber(domain: int, out: Path) -> None:
    """Child process: take ``/iaso/position`` until SIGTERM; write arrival - stamp (ms)."""
    from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState, WaitSet
    from cyclonedds.util import duration

    from robot import msgs
    from robot.dds import DdsLink

    stop = {"now": False}
    signal.signal(signal.SIGTERM, lambda *_: stop.update(now=True))
    link = DdsLink(domain_id=domain)
    reader = link.reader("position", msgs.PointStamped)
    cond = ReadCondition(reader, ViewState.Any | InstanceState.Any | SampleState.NotRead)
    ws = WaitSet(link.participant)
    ws.attach(cond)
    lat_ms: list[float] = []
    first_unix = None
    while not stop["now"]:
        ws.wait(duration(milliseconds=100))
        for msg in reader.take(N=64, condition=cond):
            if not hasattr(msg, "header"):  # a disposal notice when the writer leaves
                continue
            now = time.time()
            first_unix = first_unix or now
            lat_ms.append(1e3 * (now - (msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec)))
    out.write_text(json.dumps({"latency_ms": lat_ms, "first_unix": first_unix}))


class PoseAlone:
    """MediaPipe alone, as the take's pose workers run it: one graph per camera, the cameras
    on two threads at once, on ``n`` frames of each video decoded beforehand (RGB)."""

    def __init__(self, videos: list[Path], n: int = 20):
        from capture.pose import PoseEstimator, PoseSettings
        from iaso.videofile import frames_rgb

        self.frames = [frames_rgb(v, n) for v in videos]
        self.estimators = [PoseEstimator(PoseSettings()) for _ in videos]
        for e in self.estimators:
            e.open()

    def ms_per_frame(self) -> float:
        """Median ms a frame over both cameras (each graph reset, its first frame untimed)."""
        import threading

        times: list[float] = []

        def run(est, frames) -> None:
            est.reset()
            est.estimate(frames[0], channels="rgb")
            for f in frames[1:]:
                t = time.perf_counter()
                est.estimate(f, channels="rgb")
                times.append(1e3 * (time.perf_counter() - t))

        threads = [threading.Thread(target=run, args=(e, f))
                   for e, f in zip(self.estimators, self.frames, strict=True)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        return statistics.median(times)

    def close(self) -> None:
        for e in self.estimators:
            e.close()


def _iaso(*args: str, log: Path) -> subprocess.Popen:
    fh = open(log, "w")  # noqa: SIM115 - the child owns it until it ends
    return subprocess.Popen([sys.executable, "-m", "iaso.cli", *args], stdout=fh,
                            stderr=subprocess.STDOUT, cwd=ROOT)


def _cpu_jiffies() -> tuple[int, int]:
    """(steal, total) jiffies of the machine so far (``/proc/stat``; zeros elsewhere)."""
    try:
        fields = [int(x) for x in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    except (OSError, ValueError):
        return 0, 0
    return (fields[7] if len(fields) > 7 else 0), sum(fields[:8])


def _rows(path: Path) -> int:
    return max(0, len(path.read_text().splitlines()) - 1) if path.is_file() else 0


def take(mode: str, videos: list[Path], calibration: Path, tmp: Path, busy: bool) -> dict:
    """One take in ``mode``; the subscriber's and the session's figures."""
    tmp.mkdir(parents=True)
    got = tmp / "subscriber.json"
    sub = subprocess.Popen([sys.executable, __file__, "--subscriber", str(got)], cwd=ROOT)
    hog = subprocess.Popen([sys.executable, "-c", "while True: pass"]) if busy else None
    time.sleep(1.0)  # the subscriber joins the domain before anything is published
    out = tmp / "take"
    dom = ["--domain-id", str(DOMAIN)]
    cpu0 = _cpu_jiffies()
    t_start = time.time()
    try:
        if mode == "single":
            procs = [_iaso("record", *(a for v in videos for a in ("--source", str(v))),
                           "--calibration", str(calibration), "--out", str(out),
                           "--realtime", "--publish", *dom, log=tmp / "record.log")]
        else:
            fuser = _iaso("node", "fuser", "--calibration", str(calibration), "--cameras",
                          ",".join(CAMERAS), "--out", str(out), "--until-end", *dom,
                          log=tmp / "fuser.log")
            start = ["--start-at", f"{t_start + TWO_START_S:.3f}"]
            procs = [_iaso("node", "camera", "--source", str(v), "--name", name,
                           "--realtime", "--wait-fuser", "30", *start, *dom,
                           log=tmp / f"{name}.log")
                     for v, name in zip(videos, CAMERAS, strict=True)] + [fuser]
        for p in procs:
            if p.wait(timeout=300) != 0:
                logs = "".join(f.read_text()[-2000:] for f in sorted(tmp.glob("*.log")))
                raise SystemExit(f"{mode}: {' '.join(p.args[3:5])} failed:\n{logs}")
    finally:
        time.sleep(0.5)
        sub.send_signal(signal.SIGTERM)
        sub.wait(timeout=30)
        if hog is not None:
            hog.kill()
            hog.wait()
    cpu1 = _cpu_jiffies()
    data = json.loads(got.read_text())
    lat = sorted(data["latency_ms"])
    info = json.loads((out / "session.json").read_text())
    res = {"n": len(lat), "median": statistics.median(lat) if lat else float("nan"),
           "p95": lat[int(0.95 * (len(lat) - 1))] if lat else float("nan"),
           "max": lat[-1] if lat else float("nan"),
           "estimated": [_rows(out / f"pose2d_cam{c}.csv") for c in range(len(videos))],
           "stages": (info.get("quality") or {}).get("latency_ms"),
           "instants": info.get("frames_3d", 0),
           "first_instant_s": None,
           "steal": (cpu1[0] - cpu0[0]) / max(1, cpu1[1] - cpu0[1])}
    first = (info.get("extra") or {}).get("first_instant_unix")
    if first is not None:
        res["first_instant_s"] = first - t_start
    return res


def _line(mode: str, r: dict) -> str:
    text = (f"  {mode:6s} topic latency median {r['median']:6.1f} ms  p95 {r['p95']:6.1f} ms"
            f"  max {r['max']:6.1f} ms  ({r['n']} messages of {r['instants']} instants); "
            "frames estimated "
            f"{' + '.join(map(str, r['estimated']))} = {sum(r['estimated'])}")
    if r["first_instant_s"] is not None:
        text += f"; first instant {r['first_instant_s']:.2f} s after the command"
    text += f"; CPU stolen by the host {100 * r['steal']:.1f} %"
    if r["stages"]:
        text += "\n         stages (from capture): " + ", ".join(
            f"{k} {v['median']:.0f}/{v['p95']:.0f}/{v['max']:.0f}" for k, v in
            r["stages"].items() if isinstance(v, dict)) + " ms (median/p95/max)"
    return text


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="takes per mode (default 5)")
    ap.add_argument("--mode", choices=("single", "two", "both"), default="both")
    ap.add_argument("--busy", action="store_true", help="one CPU-bound process beside")
    ap.add_argument("--frames", type=int, default=500, help="frames per camera (default 500)")
    ap.add_argument("--keep", type=Path, metavar="DIR",
                    help="keep the takes, logs and subscriber figures in DIR")
    ap.add_argument("--subscriber", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.subscriber:
        subscriber(DOMAIN, args.subscriber)
        return 0
    from calibration.importers import qualisys
    from calibration.toml_io import save_rig
    from capture.samples import fetch_demo

    demo = fetch_demo()
    cache = Path.home() / ".cache" / "iaso-mocap" / "bench"
    videos = [looped_video(demo / "videos" / f"{c}.mp4", args.frames,
                           cache / f"loop{args.frames}" / f"{c}.mp4") for c in CAMERAS]
    modes = ("single", "two") if args.mode == "both" else (args.mode,)
    results: dict[str, list[dict]] = {m: [] for m in modes}
    with tempfile.TemporaryDirectory() as scratch:
        tmp = str(args.keep) if args.keep else scratch
        Path(tmp).mkdir(parents=True, exist_ok=True)
        cal = Path(tmp) / "demo.toml"
        save_rig(qualisys.read(demo / "calibration" / "Calib.qca.txt"), cal)
        print(f"{args.frames} frames per camera at 60 fps, {os.cpu_count()} cores, "
              f"{'one busy process beside' if args.busy else 'nothing else started'}, "
              f"load average before: {os.getloadavg()[0]:.1f}", flush=True)
        machine = PoseAlone(videos)
        speeds: list[float] = []
        for run in range(args.runs):
            speeds.append(machine.ms_per_frame())
            print(f"run {run + 1}: MediaPipe alone {speeds[-1]:.1f} ms a frame (two cameras "
                  "at once)", flush=True)
            for mode in modes:  # interleaved: both modes see the same machine
                r = take(mode, videos, cal, Path(tmp) / f"{mode}{run}", args.busy)
                results[mode].append(r)
                print(_line(mode, r), flush=True)
        machine.close()
    print("summary (median over runs; worst run in brackets):")
    print(f"  machine: MediaPipe alone {statistics.median(speeds):.1f} ms a frame "
          f"[{max(speeds):.1f}]")
    for mode, rs in results.items():
        med = statistics.median(r["median"] for r in rs)
        p95 = statistics.median(r["p95"] for r in rs)
        frames = statistics.median(sum(r["estimated"]) for r in rs)
        print(f"  {mode:6s} median {med:6.1f} ms [{max(r['median'] for r in rs):.1f}]  p95 "
              f"{p95:6.1f} ms [{max(r['p95'] for r in rs):.1f}]  frames estimated {frames:.0f}")
    if len(modes) == 2:
        ratios = [sum(a["estimated"]) / max(1, sum(b["estimated"]))
                  for a, b in zip(results["single"], results["two"], strict=True)]
        print("  single / two frames estimated, per run: "
              + ", ".join(f"{100 * x:.0f} %" for x in ratios) + " (target >= 95 %)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
