"""Speed of MediaPipe's full and heavy landmark models, in the same run.

The 100 frames of one demo video (1080x1920, decoded beforehand as the pipeline decodes
them, RGB, held in memory) through one `PoseEstimator` per model; then two estimators in
two threads on two cameras' frames, as a two-camera take runs them
(`bench_pipeline.pose_alone`: the steady-state rate after its warm-up frames). Rounds are
interleaved so both models see the same machine load; the median round is reported, with
heavy's rate as a share of full's. Needs the heavy model (``make models``).

Run: ``GLOG_minloglevel=2 .venv/bin/python benchmarks/bench_pose_models.py [--rounds 3]``
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
from pathlib import Path

os.environ.setdefault("GLOG_minloglevel", "2")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_pipeline import pose_alone

from capture.pose import PoseSettings
from capture.pose_models import INSTALL_HINT, MODELS, is_installed
from capture.samples import fetch_demo
from iaso.videofile import frames_rgb as decode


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
            cases[model, n].append(pose_alone(frames[:n], PoseSettings(model=model)))
    med = {k: statistics.median(v) for k, v in cases.items()}
    print(f"{len(frames[0])} frames of {frames[0][0].shape[1]}x{frames[0][0].shape[0]}, "
          f"median of {args.rounds} rounds")
    for n, unit in ((1, "frames/s, one camera"), (2, "frame pairs/s, two cameras")):
        print(f"full  {med['full', n]:5.1f} {unit}")
        print(f"heavy {med['heavy', n]:5.1f} {unit}: {med['heavy', n] / med['full', n]:.2f}x full")
    return 0


if __name__ == "__main__":
    sys.exit(main())
