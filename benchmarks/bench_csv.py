"""Reading a session's tables: an 18,000-row ``pose3d.csv`` (15 minutes at 20 fps, posture
columns, a few landmarks missing) and a ``pose2d_camN.csv`` of the same length, through
`iaso.csvio` (target: pose3d.csv in 0.5 s or less).

Run: ``.venv/bin/python benchmarks/bench_csv.py [--rows 18000]``
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from iaso import csvio
from iaso.skeleton import N_LANDMARKS


def tables(rows: int, folder: Path) -> tuple[Path, Path]:
    """A pose3d.csv and a pose2d_cam0.csv of ``rows`` frames, written by `iaso.csvio`."""
    rng = np.random.default_rng(0)
    points = rng.normal(0.0, 0.5, (rows, N_LANDMARKS, 3)) + np.array([0.0, 0.0, 1.0])
    points[rng.random((rows, N_LANDMARKS)) < 0.05] = np.nan
    err = np.where(np.isnan(points[..., 0]), np.nan, rng.uniform(0, 8, (rows, N_LANDMARKS)))
    ncams = np.where(np.isnan(points[..., 0]), 0, 2)
    t = np.arange(rows) / 20.0
    posture = np.where((t // 10) % 2 == 0, "sitting", "standing")
    p3 = folder / "pose3d.csv"
    with csvio.CsvWriter(p3, csvio.pose3d_columns(["posture", "posture_confidence"])) as w:
        for i in range(rows):
            w.write(csvio.pose3d_row(i, t[i], 1.7e9 + t[i], points[i], err[i], ncams[i],
                                     [str(posture[i]), "0.97"]))
    kp = np.concatenate([rng.uniform(0, 1900, (rows, N_LANDMARKS, 2)),
                         rng.uniform(0, 1, (rows, N_LANDMARKS, 1))], axis=-1)
    p2 = folder / "pose2d_cam0.csv"
    with csvio.CsvWriter(p2, csvio.pose2d_columns()) as w:
        for i in range(rows):
            w.write(csvio.pose2d_row(i, t[i], kp[i]))
    return p3, p2


def best_of(fn, repeats: int = 3) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=18_000)
    rows = parser.parse_args().rows
    with tempfile.TemporaryDirectory() as tmp:
        p3, p2 = tables(rows, Path(tmp))
        mb3, mb2 = p3.stat().st_size / 1e6, p2.stat().st_size / 1e6
        t3 = best_of(lambda: csvio.read_pose3d(p3))
        t2 = best_of(lambda: csvio.read_pose2d(p2))
    print(f"read_pose3d, {rows} rows ({mb3:.1f} MB): {t3:.3f} s (target <= 0.5 s)")
    print(f"read_pose2d, {rows} rows ({mb2:.1f} MB): {t2:.3f} s")


if __name__ == "__main__":
    main()
