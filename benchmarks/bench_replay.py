"""Replay redraw speed: the 33-landmark stickman on the Tk canvas (target >= 30 fps), the
whole replay window (stickman + two camera videos with 2D skeletons), and the PIL export.

Usage: ``python benchmarks/bench_replay.py [SESSION]``. Without SESSION the two demo videos
(cam01, cam02) are recorded first with the calibrated pipeline into a temporary folder.
Without DISPLAY an Xvfb server is started for the run.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("GLOG_minloglevel", "2")


@contextlib.contextmanager
def display():
    """Use $DISPLAY, or start Xvfb on a free display number for the duration."""
    if os.environ.get("DISPLAY"):
        yield os.environ["DISPLAY"]
        return
    xvfb = shutil.which("Xvfb")
    if xvfb is None:
        raise SystemExit("no DISPLAY and no Xvfb: apt-get install -y xvfb (or make sysdeps)")
    n = next(n for n in range(91, 200) if not Path(f"/tmp/.X{n}-lock").exists())
    proc = subprocess.Popen([xvfb, f":{n}", "-screen", "0", "1600x1000x24", "-nolisten",
                             "tcp"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    sock = Path(f"/tmp/.X11-unix/X{n}")
    t0 = time.monotonic()
    while not sock.exists() and time.monotonic() - t0 < 10:
        time.sleep(0.05)
    os.environ["DISPLAY"] = f":{n}"
    try:
        yield f":{n}"
    finally:
        del os.environ["DISPLAY"]
        proc.terminate()
        proc.wait(timeout=10)


def record_demo(folder: Path) -> Path:
    from calibration.importers import qualisys
    from capture.pipeline import Pipeline, PipelineSettings
    from capture.samples import fetch_demo

    demo = fetch_demo()
    rig = qualisys.read(demo / "calibration" / "Calib.qca.txt")
    specs = [str(demo / "videos" / f"cam0{i}.mp4") for i in (1, 2)]
    Pipeline(specs, rig=rig, settings=PipelineSettings(), folder=folder / "take").run()
    return folder / "take"


def rate(fn, n: int) -> float:
    t0 = time.perf_counter()
    for i in range(n):
        fn(i)
    return n / (time.perf_counter() - t0)


def measure(session: Path, rounds: int) -> None:
    import tkinter as tk

    from replay.export import FrameComposer
    from replay.session_data import load_session
    from replay.window import ReplayWindow

    data = load_session(session)
    n = len(data)
    root = tk.Tk()
    win = ReplayWindow(root, data)
    root.update()
    stick = win.stick

    def draw_3d(i: int) -> None:
        stick.show(data.points[i % n])
        root.update()

    def orbit(i: int) -> None:  # mouse drag: every item moves, grid included
        stick.orbit(1.0, 0.0)
        root.update()

    def window(i: int) -> None:
        win.show(i % n)
        root.update()

    shown = []
    real_show = win.show
    win.show = lambda i: shown.append(i) or real_show(i)
    win.home()
    shown.clear()
    win.toggle()
    t0 = time.perf_counter()
    while win.timeline.playing:
        root.update()
    play_s = time.perf_counter() - t0
    win.show = real_show
    draw_3d(0)
    fps_3d = rate(draw_3d, rounds * n)
    fps_orbit = rate(orbit, rounds * n)
    fps_window = rate(window, n)  # decodes 2 videos per frame: one pass is enough
    win.close()
    comp = FrameComposer(data, [None] * len(data.cameras), height=480)
    fps_pil = rate(lambda i: comp.compose(i % n), n)
    print(f"session: {session} ({n} frames, {len(data.cameras)} cameras, "
          f"{int(data.points.shape[1])} landmarks)")
    print(f"stickman redraw on the Tk canvas      : {fps_3d:7.1f} fps (target >= 30)")
    print(f"stickman + grid while orbiting (drag) : {fps_orbit:7.1f} fps")
    print(f"whole replay window (3D + 2 videos)   : {fps_window:7.1f} fps")
    print(f"PIL export frame (3D, no video)       : {fps_pil:7.1f} fps")
    print(f"playback at 1x: {data.time_s[-1] - data.time_s[0]:.2f} s of session in "
          f"{play_s:.2f} s, {len(set(shown))} of {n} frames shown "
          f"({len(set(shown)) / play_s:.1f} per second)")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("session", nargs="?", type=Path)
    p.add_argument("--rounds", type=int, default=5, help="passes over the frames (3D redraw)")
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp, display():
        session = args.session or record_demo(Path(tmp))
        measure(session, args.rounds)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
