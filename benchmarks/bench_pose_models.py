"""Speed of MediaPipe's full and heavy landmark models, in the same run.

The 100 frames of one demo video (1088x1920, decoded beforehand as the pipeline decodes
them, RGB, held in memory) through one `PoseEstimator` per model; then two estimators in
two threads on two cameras' frames, as a two-camera take runs them. Rounds are interleaved
so both models see the same machine load; the median round is reported, with heavy's rate
as a share of full's. Needs the heavy model (``make models``).

Run: ``GLOG_minloglevel=2 .venv/bin/python benchmarks/bench_pose_models.py [--rounds 3]``
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import threading
import time
from pathlib import Path

os.environ.setdefault("GLOG_minloglevel", "2")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from capture.pose import PoseEstimator, PoseSettings
from capture.pose_models import INSTALL_HINT, MODELS, is_installed
from capture.samples import fetch_demo
from capture.videofile import frames_rgb as decode

WARMUP = 5


def rate(model: str, frames_per_cam: list[list]) -> float:
    """Steady-state frames (or frame pairs) per second, one estimator per camera."""
    spent = [0.0] * len(frames_per_cam)

    def work(cam: int, frames: list) -> None:
        with PoseEstimator(PoseSettings(model=model)) as est:
            for k, img in enumerate(frames):
                if k == WARMUP:
                    start = time.perf_counter()
                est.estimate(img, k / 60, channels="rgb")
            spent[cam] = time.perf_counter() - start

    threads = [threading.Thread(target=work, args=(c, f)) for c, f in enumerate(frames_per_cam)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    return (len(frames_per_cam[0]) - WARMUP) / max(spent)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    if not is_installed("heavy"):
        print(f"heavy pose model not installed: {INSTALL_HINT}")
        return 1
    demo = fetch_demo()
    frames = [decode(demo / "videos" / f"cam0{c}.mp4") for c in (1, 2)]
    cases = {(m, n): [] for m in MODELS for n in (1, 2)}
    for _ in range(args.rounds):
        for model, n in cases:
            cases[model, n].append(rate(model, frames[:n]))
    med = {k: statistics.median(v) for k, v in cases.items()}
    print(f"{len(frames[0])} frames of {frames[0][0].shape[1]}x{frames[0][0].shape[0]}, "
          f"median of {args.rounds} rounds")
    for n, unit in ((1, "frames/s, one camera"), (2, "frame pairs/s, two cameras")):
        print(f"full  {med['full', n]:5.1f} {unit}")
        print(f"heavy {med['heavy', n]:5.1f} {unit}: {med['heavy', n] / med['full', n]:.2f}x full")
    return 0


if __name__ == "__main__":
    sys.exit(main())
