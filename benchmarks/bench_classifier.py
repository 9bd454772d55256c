"""Cost of posture classification per frame (target: < 1 ms), live and offline.

Poses: the Kinect TUG trials when ../shared/data is present, else a synthetic sit/stand
sequence. Wall-clock figures per call suffer when the machine is loaded (other processes
take the core mid-call); the CPU time of the whole loop over the frame count is the cost
itself, so both are printed, with the load average. Usage::

    .venv/bin/python benchmarks/bench_classifier.py
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from classifier.labelling import label_recording  # noqa: E402
from classifier.live import LivePostureClassifier  # noqa: E402
from classifier.model import default_model  # noqa: E402
from iaso.paths import SHARED_DATA  # noqa: E402


def poses() -> tuple[np.ndarray, str, str]:
    npz = SHARED_DATA / "tug_kinect_dev" / "tug_kinect_dev.npz"
    if npz.is_file():
        from iaso.kinect import load_kinect_trials

        trials = load_kinect_trials(npz)[:6]
        return np.concatenate([t.points for t in trials]), "+y", "Kinect TUG trials 0-5"
    from tests.classifier.skeletons import sequence

    pts, _, _ = sequence([("standing", 10.0), ("sitting", 10.0)] * 5)
    return pts, "+z", "synthetic sit/stand sequence"


def main() -> None:
    t0 = time.perf_counter()
    model = default_model()
    fit_ms = (time.perf_counter() - t0) * 1e3
    points, up, what = poses()
    n = len(points)
    t_s = np.arange(n) / 30.0
    clf = LivePostureClassifier(model=model, up_axis=up)
    for i in range(20):  # warm-up
        clf.update(points[i], t_s[i])
    clf = LivePostureClassifier(model=model, up_axis=up)
    per = np.empty(n)
    cpu0 = time.process_time()
    for i in range(n):
        a = time.perf_counter()
        clf.update(points[i], t_s[i])
        per[i] = time.perf_counter() - a
    cpu_ms = (time.process_time() - cpu0) * 1e3 / n
    a = time.perf_counter()
    label_recording(points, t_s, up, model, offline=True)
    offline_ms = (time.perf_counter() - a) * 1e3
    print(f"poses: {n} frames ({what}); default model: {len(model.labels_)} samples, "
          f"fitted in {fit_ms:.0f} ms")
    print(f"live   LivePostureClassifier.update: mean {per.mean() * 1e3:.3f} ms/frame, "
          f"median {np.median(per) * 1e3:.3f}, p99 {np.percentile(per, 99) * 1e3:.3f}, "
          f"max {per.max() * 1e3:.3f}  (target < 1 ms)")
    print(f"live   CPU time {cpu_ms:.3f} ms/frame (whole loop; load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    print(f"offline label_recording: {offline_ms / n:.3f} ms/frame ({offline_ms:.0f} ms for "
          f"{n} frames)")


if __name__ == "__main__":
    main()
