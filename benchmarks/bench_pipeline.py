"""Pipeline throughput vs pose estimation alone, on the two demo videos, in the same run.

Pose alone: the decoded frames of cam01 and cam02 (held in memory) through one MediaPipe
instance per camera in two threads. End to end: `Pipeline` on the two video files offline
(decode, pose, pairing, robust triangulation, One-Euro, posture, CSV writing) without video
encoding (what ``iaso process`` does), and with it (``iaso record``). Rounds are interleaved
so both see the same machine load; the median round is reported.

Run: ``GLOG_minloglevel=2 .venv/bin/python benchmarks/bench_pipeline.py [--rounds 3]``
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

os.environ.setdefault("GLOG_minloglevel", "2")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import cv2

from calibration.importers import import_qualisys
from capture.pipeline import Pipeline, PipelineSettings
from capture.pose import PoseEstimator
from capture.samples import fetch_demo


def decode(path: Path) -> list:
    cap = cv2.VideoCapture(str(path))
    frames = []
    while True:
        ok, img = cap.read()
        if not ok:
            return frames
        frames.append(img)


def pose_alone(frames_per_cam: list[list]) -> float:
    """Frame pairs per second of pose estimation alone (instances created in the timing)."""
    def work(frames):
        with PoseEstimator() as est:
            for k, img in enumerate(frames):
                est.estimate(img, k / 60)

    threads = [threading.Thread(target=work, args=(f,)) for f in frames_per_cam]
    t = time.perf_counter()
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    return len(frames_per_cam[0]) / (time.perf_counter() - t)


def end_to_end(videos: list[Path], rig, write_video: bool) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        pipe = Pipeline([str(v) for v in videos], rig=rig, folder=Path(tmp) / "take",
                        settings=PipelineSettings(write_video=write_video))
        t = time.perf_counter()
        summary = pipe.run()
        return summary.frames_3d / (time.perf_counter() - t)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    demo = fetch_demo()
    videos = [demo / "videos" / "cam01.mp4", demo / "videos" / "cam02.mp4"]
    rig = import_qualisys(demo / "calibration" / "Calib.qca.txt")
    frames = [decode(v) for v in videos]
    results: dict[str, list[float]] = {"pose alone": [], "end to end (process)": [],
                                       "end to end + video (record)": []}
    for _ in range(args.rounds):
        results["pose alone"].append(pose_alone(frames))
        results["end to end (process)"].append(end_to_end(videos, rig, write_video=False))
        results["end to end + video (record)"].append(end_to_end(videos, rig, write_video=True))
    base = statistics.median(results["pose alone"])
    print(f"demo cam01+cam02, {len(frames[0])} frame pairs of 1080x1920, {os.cpu_count()} cores, "
          f"{args.rounds} interleaved rounds (median)")
    for name, vals in results.items():
        med = statistics.median(vals)
        print(f"  {name:30s} {med:6.1f} frame pairs/s   ratio to pose alone {med / base:5.2f}"
              f"   (rounds: {', '.join(f'{v:.1f}' for v in vals)})")


if __name__ == "__main__":
    main()
