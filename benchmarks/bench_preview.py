"""Cost of the app's live preview + live 3D view on the capture pipeline (target <= 10 %).

Runs the calibrated pipeline offline on the two demo videos (cam01, cam02; 100 frames) with
no listener, and with the app's `LatestInstant` listener plus a thread doing the GUI's
preview work (both camera pictures shrunk with their 2D skeletons, the posture label text,
the live 3D projection) at the GUI's poll rate (`app.preview.POLL_MS`), without Tk.
Runs alternate (A B A B ...) in one process so machine load hits both alike.

Usage: ``python benchmarks/bench_preview.py [--repeats N]``
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("GLOG_minloglevel", "2")


class PreviewLoad(threading.Thread):
    """The GUI's poll loop without Tk: every POLL_MS take the newest instant and render it."""

    def __init__(self, slot, up_axis: str):
        super().__init__(name="preview-poll", daemon=True)
        from app.preview import POLL_MS, LiveView3D

        self.slot, self.up_axis = slot, up_axis
        self.interval_s = POLL_MS / 1000
        self.view = LiveView3D()
        self.stop = threading.Event()
        self.rendered = 0
        self.busy_s = 0.0

    def run(self) -> None:
        from app.preview import render_instant
        from app.preview_panel import CAMERA_BOX

        while not self.stop.wait(self.interval_s):
            inst = self.slot.take()
            if inst is None:
                continue
            t = time.perf_counter()
            pf = render_instant(inst, self.up_axis, CAMERA_BOX)
            self.view.project(pf.points_z_up)
            _ = f"posture: {pf.posture} ({pf.posture_confidence:.0%})"
            for img in pf.pictures.values():
                img.tobytes()  # what PhotoImage.paste reads
            self.busy_s += time.perf_counter() - t
            self.rendered += 1


def one_run(specs, rig, with_preview: bool) -> tuple[float, float, int, float]:
    """(3D frames per second of wall time, process CPU seconds per 3D frame, previews
    rendered, seconds spent rendering them)."""
    from app.preview import LatestInstant
    from capture.pipeline import Pipeline, PipelineSettings

    slot = LatestInstant() if with_preview else None
    pipe = Pipeline(specs, rig=rig, settings=PipelineSettings(),
                    listeners=[slot] if slot else [])
    load = PreviewLoad(slot, rig.up_axis) if slot else None
    cpu0 = time.process_time()
    if load:
        load.start()
    summary = pipe.run()
    if load:
        load.stop.set()
        load.join()
    cpu = (time.process_time() - cpu0) / summary.frames_3d
    return summary.frames_3d / summary.wall_s, cpu, (load.rendered if load else 0), \
        (load.busy_s if load else 0.0)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=3, help="runs of each kind (alternating)")
    args = p.parse_args()
    from calibration.importers import import_qualisys
    from capture.samples import fetch_demo

    demo = fetch_demo()
    rig = import_qualisys(demo / "calibration" / "Calib.qca.txt")
    specs = [str(demo / "videos" / f"cam0{i}.mp4") for i in (1, 2)]
    one_run(specs, rig, False)  # warm-up: model files, caches
    runs: dict[bool, list[tuple[float, float]]] = {False: [], True: []}
    renders, busy = 0, 0.0
    for _ in range(args.repeats):
        for with_preview in (False, True):
            fps, cpu, n, b = one_run(specs, rig, with_preview)
            runs[with_preview].append((fps, cpu))
            renders, busy = renders + n, busy + b
    med = {k: (statistics.median(f for f, _ in v), statistics.median(c for _, c in v))
           for k, v in runs.items()}
    for k, name in ((False, "pipeline alone         "), (True, "pipeline + preview + 3D")):
        listing = ", ".join(f"{f:.2f}" for f, _ in runs[k])
        print(f"{name}: {med[k][0]:6.2f} fps median (runs {listing}); "
              f"CPU {1000 * med[k][1]:.0f} ms per 3D frame")
    print(f"previews rendered      : {renders} ({1000 * busy / max(1, renders):.1f} ms wall each)")
    ratio = med[True][0] / med[False][0]
    cpu_cost = 100 * (med[True][1] / med[False][1] - 1)
    print(f"throughput ratio       : {ratio:.3f} -> cost {100 * (1 - ratio):.1f} % "
          "(target <= 10 %)")
    print(f"CPU time ratio         : {med[True][1] / med[False][1]:.3f} -> cost {cpu_cost:.1f} %"
          " (robust to other load on the machine)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
