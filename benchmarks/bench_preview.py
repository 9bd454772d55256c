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
        self.cpu_s = 0.0  # CPU time of this thread only
        self.frames = 0  # 3D frames of the run it watched

    def run(self) -> None:
        from app.preview import render_instant
        from app.preview_panel import CAMERA_BOX

        while not self.stop.wait(self.interval_s):
            inst = self.slot.take()
            if inst is None:
                continue
            t, c = time.perf_counter(), time.thread_time()
            pf = render_instant(inst, self.up_axis, CAMERA_BOX)
            self.view.project(pf.points_z_up)
            _ = f"posture: {pf.posture} ({pf.posture_confidence:.0%})"
            for img in pf.pictures.values():
                img.tobytes()  # what PhotoImage.paste reads
            self.busy_s += time.perf_counter() - t
            self.cpu_s += time.thread_time() - c
            self.rendered += 1


def one_run(specs, rig, with_preview: bool) -> tuple[float, float, PreviewLoad | None]:
    """(3D frames per second of wall time, process CPU seconds per 3D frame, the preview
    thread with its counters)."""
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
    if load:
        load.frames = summary.frames_3d
    return summary.frames_3d / summary.wall_s, cpu, load


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=3, help="runs of each kind (alternating)")
    args = p.parse_args()
    from calibration.importers import qualisys
    from capture.samples import fetch_demo

    demo = fetch_demo()
    rig = qualisys.read(demo / "calibration" / "Calib.qca.txt")
    specs = [str(demo / "videos" / f"cam0{i}.mp4") for i in (1, 2)]
    one_run(specs, rig, False)  # warm-up: model files, caches
    runs: dict[bool, list[tuple[float, float]]] = {False: [], True: []}
    loads: list[PreviewLoad] = []
    for _ in range(args.repeats):
        for with_preview in (False, True):
            fps, cpu, load = one_run(specs, rig, with_preview)
            runs[with_preview].append((fps, cpu))
            if load is not None:
                loads.append(load)
    med = {k: (statistics.median(f for f, _ in v), statistics.median(c for _, c in v))
           for k, v in runs.items()}
    for k, name in ((False, "pipeline alone         "), (True, "pipeline + preview + 3D")):
        listing = ", ".join(f"{f:.2f}" for f, _ in runs[k])
        print(f"{name}: {med[k][0]:6.2f} fps median (runs {listing}); "
              f"CPU {1000 * med[k][1]:.0f} ms per 3D frame")
    renders = sum(ld.rendered for ld in loads)
    cpu_each = 1000 * sum(ld.cpu_s for ld in loads) / renders
    wall_each = 1000 * sum(ld.busy_s for ld in loads) / renders
    print(f"previews rendered      : {renders}, {cpu_each:.1f} ms CPU ({wall_each:.1f} ms wall) "
          "each")
    paired = [b[0] / a[0] for a, b in zip(runs[False], runs[True], strict=True)]
    ratio = statistics.median(paired)
    print(f"throughput ratio       : {ratio:.3f} median of pairs "
          f"({', '.join(f'{r:.2f}' for r in paired)}) -> cost {100 * (1 - ratio):.1f} % "
          "(target <= 10 %)")
    cpu_ratio = med[True][1] / med[False][1]
    print(f"process CPU ratio      : {cpu_ratio:.3f} -> cost {100 * (cpu_ratio - 1):.1f} %")
    frames = sum(ld.frames for ld in loads)
    share = sum(ld.cpu_s for ld in loads) / (med[False][1] * frames)
    print(f"preview thread CPU     : {100 * share:.1f} % of the pipeline's own CPU time "
          "(the work the preview adds, free of other load on the machine)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
