"""Export sizes and times for a 10-minute 60 fps session (36 000 frames, 33 landmarks).

The session is made of known poses (`tests.kinematics.skeletons`) with every landmark
present, written as a ``pose3d.csv`` in a temporary folder; then ``iaso angles`` and each
``iaso export`` run on it, through the same functions as the command line. Prints seconds
and megabytes per file, and each time as a ratio to reading the ``pose3d.csv`` (the step
every export starts with), which holds on a busy machine better than the seconds do.

Usage: ``python benchmarks/bench_exports.py [--minutes 10] [--fps 60]``
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _session(folder: Path, frames: int, fps: float) -> Path:
    from iaso.skeleton import LANDMARK_NAMES
    from tests.kinematics.sessions import poses, write_session

    pts = poses(frames)
    # the landmarks no angle needs (face, hands) near the head and wrists, so every
    # marker of the file holds numbers, as in a real take
    rng = np.random.default_rng(0)
    missing = np.isnan(pts[0]).any(axis=-1)
    pts[:, missing] = pts[:, [LANDMARK_NAMES.index("left_shoulder")]] + rng.normal(
        0, 0.05, (frames, int(missing.sum()), 3))
    return write_session(folder / "take", pts, fps=fps)


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--fps", type=float, default=60.0)
    args = parser.parse_args()
    from iaso import csvio
    from iaso.cli import main as iaso

    frames = round(args.minutes * 60 * args.fps)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        folder = _session(Path(tmp), frames, args.fps)
        print(f"{frames} frames ({args.minutes:g} min at {args.fps:g} fps), pose3d.csv "
              f"{(folder / 'pose3d.csv').stat().st_size / 1e6:.1f} MB, made in "
              f"{time.perf_counter() - t0:.1f} s")
        read_s = _timed(lambda: csvio.read_pose3d(folder / "pose3d.csv"))
        print(f"{'read pose3d.csv':28s} {read_s:6.2f} s   1.00x")
        jobs = {"iaso angles (angles.csv)": (["angles", str(folder)], folder / "angles.csv")}
        for fmt in ("trc", "c3d", "mot"):
            out = Path(tmp) / f"take.{fmt}"
            jobs[f"iaso export {fmt}"] = (["-q", "export", fmt, str(folder), "--out", str(out)],
                                          out)
        for name, (argv, out) in jobs.items():
            took = _timed(lambda argv=argv: iaso(argv))
            print(f"{name:28s} {took:6.2f} s  {took / read_s:5.2f}x   "
                  f"{out.stat().st_size / 1e6:6.1f} MB")


if __name__ == "__main__":
    main()
