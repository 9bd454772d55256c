"""What publishing costs the capture pipeline: the demo with and without ``--publish``.

One run alternates takes without and with the publisher (A B A B ...), each take the same
two demo videos (cam01 + cam02, Qualisys calibration) through `capture.pipeline.Pipeline`
recording into a temporary folder (no video). A subscriber process on the same machine
takes every published topic, so the samples really travel (loopback only). Prints the
pipeline's synchronised frames per second for both, the relative cost, and what the
listener costs the pipeline thread per instant (it only queues).

    .venv/bin/python benchmarks/bench_publish.py [--frames 100] [--repeats 4]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("GLOG_minloglevel", "2")
os.environ.setdefault(
    "CYCLONEDDS_URI", "<CycloneDDS><Domain><General><Interfaces><NetworkInterface name=\"lo\"/>"
    "</Interfaces></General></Domain></CycloneDDS>")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

DOMAIN = 231
TOPICS = ("posture", "posture_change", "position", "skeleton", "tug_phase")


def subscriber() -> None:
    """Child process: take every sample of every topic until killed; print the count."""
    from robot import msgs
    from robot.dds import DdsLink

    types = {"position": msgs.PointStamped, "skeleton": msgs.MarkerArray}
    link = DdsLink(domain_id=DOMAIN)
    readers = [link.reader(t, types.get(t, msgs.String)) for t in TOPICS]
    n = 0
    try:
        while True:
            for r in readers:
                n += len(r.take(N=64))
            time.sleep(0.005)
    except KeyboardInterrupt:
        print(n, flush=True)


def take(rig, videos: list[str], frames: int, publish: bool) -> dict[str, float]:
    from capture.pipeline import Pipeline, PipelineSettings
    from robot.publisher import open_publisher

    publisher, calls = None, []
    if publish:
        publisher = open_publisher(rig, domain_id=DOMAIN)

    def timed(inst, on_instant=publisher.on_instant if publisher else lambda _inst: None):
        # plain takes time a do-nothing listener: the baseline of this measurement
        t = time.perf_counter()
        on_instant(inst)
        calls.append(time.perf_counter() - t)

    listeners = [timed]
    cpu0 = time.process_time()
    with tempfile.TemporaryDirectory() as tmp:
        settings = PipelineSettings(max_frames=frames, write_video=False, smooth=False)
        pipe = Pipeline(videos, rig=rig, settings=settings, folder=Path(tmp) / "take",
                        listeners=listeners)
        summary = pipe.run()
    out = {"fps": summary.frames_3d / summary.wall_s, "frames": summary.frames_3d,
           "cpu_per_instant_s": (time.process_time() - cpu0) / summary.frames_3d}
    out.update(call_mean_us=1e6 * statistics.mean(calls), call_max_us=1e6 * max(calls))
    if publisher is not None:
        publisher.close()
        s = publisher.stats
        out.update(sent=s.sent, dropped=s.dropped, publish_cpu_s=s.cpu_s / max(s.sent, 1))
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=100, help="instants per take")
    parser.add_argument("--repeats", type=int, default=4, help="takes of each kind")
    parser.add_argument("--subscriber", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.subscriber:
        subscriber()
        return 0
    from calibration.importers import qualisys
    from capture.samples import fetch_demo

    demo = fetch_demo()
    rig = qualisys.read(demo / "calibration" / "Calib.qca.txt")
    videos = [str(demo / "videos" / f"cam0{i}.mp4") for i in (1, 2)]
    sub = subprocess.Popen([sys.executable, __file__, "--subscriber"],
                           stdout=subprocess.PIPE, text=True)
    results: dict[bool, list[dict[str, float]]] = {False: [], True: []}
    try:
        take(rig, videos, 10, True)  # warm-up: model files, DDS discovery
        for _ in range(args.repeats):
            for publish in (False, True):
                r = take(rig, videos, args.frames, publish)
                results[publish].append(r)
                print(f"  {'publish' if publish else 'plain  '}: {r['fps']:.2f} frames/s, "
                      f"{1e3 * r['cpu_per_instant_s']:.0f} ms CPU/instant", flush=True)
    finally:
        sub.send_signal(subprocess.signal.SIGINT)
        received = sub.communicate(timeout=10)[0].strip()
    plain = statistics.median(r["fps"] for r in results[False])
    pub = statistics.median(r["fps"] for r in results[True])
    cpu_plain = statistics.median(r["cpu_per_instant_s"] for r in results[False])
    cpu_pub = statistics.median(r["cpu_per_instant_s"] for r in results[True])
    cpu_sender = statistics.median(r["publish_cpu_s"] for r in results[True])
    calls = results[True]
    print(f"pipeline throughput, {args.frames} instants x {args.repeats} takes each, 2 cameras:")
    print(f"  without publishing: {plain:.2f} frames/s (median), "
          f"{1e3 * cpu_plain:.1f} ms CPU per instant")
    print(f"  with publishing:    {pub:.2f} frames/s (median), "
          f"{1e3 * cpu_pub:.1f} ms CPU per instant")
    pairs = [1 - b["fps"] / a["fps"] for a, b in zip(results[False], results[True],
                                                       strict=True)]
    print(f"  wall-clock cost: {100 * (plain - pub) / plain:+.1f} % of throughput "
          f"(medians); per A/B pair: {', '.join(f'{100 * p:+.0f} %' for p in pairs)} "
          "(target <= 5 %; wall clock is noisy on a shared machine)")
    print(f"  publisher thread: {1e3 * cpu_sender:.2f} ms CPU per instant = "
          f"{100 * cpu_sender / cpu_plain:.1f} % of the pipeline's CPU per instant")
    for label, rs in (("publisher listener", calls), ("do-nothing listener", results[False])):
        print(f"  {label} on the pipeline thread (wall, GIL waits included): mean "
              f"{statistics.mean(c['call_mean_us'] for c in rs):.0f} us, max "
              f"{max(c['call_max_us'] for c in rs):.0f} us per instant")
    print(f"  published instants: {sum(c['sent'] for c in calls):.0f} sent, "
          f"{sum(c['dropped'] for c in calls):.0f} dropped; subscriber took {received} samples")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
