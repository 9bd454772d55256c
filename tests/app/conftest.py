"""Fixtures for driving the real Tk app: a private Xvfb display and a Tk root on it."""

from __future__ import annotations

import contextlib
import gc
import os
import shutil
import subprocess
import time
from collections.abc import Callable
from pathlib import Path

import pytest

SCREEN = "1600x1000x24"


def _free_display() -> int:
    for n in range(91, 200):
        if not Path(f"/tmp/.X{n}-lock").exists() and not Path(f"/tmp/.X11-unix/X{n}").exists():
            return n
    raise RuntimeError("no free X display number in :91..:199")


@pytest.fixture(scope="session")
def xdisplay():
    """Start Xvfb on a free display, point DISPLAY at it, stop it afterwards."""
    xvfb = shutil.which("Xvfb")
    if xvfb is None:
        pytest.skip("Xvfb is not installed (make sysdeps, or apt-get install -y xvfb xdotool)")
    for _attempt in range(5):
        n = _free_display()
        proc = subprocess.Popen([xvfb, f":{n}", "-screen", "0", SCREEN, "-nolisten", "tcp"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        sock = Path(f"/tmp/.X11-unix/X{n}")
        t0 = time.monotonic()
        while proc.poll() is None and not sock.exists() and time.monotonic() - t0 < 10:
            time.sleep(0.05)
        if proc.poll() is None and sock.exists():
            break
        proc.kill()
    else:
        pytest.skip("Xvfb would not start")
    old = os.environ.get("DISPLAY")
    os.environ["DISPLAY"] = f":{n}"
    yield f":{n}"
    if old is None:
        os.environ.pop("DISPLAY", None)
    else:
        os.environ["DISPLAY"] = old
    proc.terminate()
    proc.wait(timeout=10)


@pytest.fixture
def tk_root(xdisplay):
    import tkinter as tk

    root = tk.Tk()
    root.geometry("+0+0")
    yield root
    with contextlib.suppress(tk.TclError):  # the app may have closed its own window
        root.destroy()
    # Collect the dead widgets' Tk variables here, on the Tk thread, not later in whatever
    # thread (a capture worker) the garbage collector happens to run in.
    gc.collect()


def pump(root, until: Callable[[], bool] = lambda: False, timeout_s: float = 1.0) -> bool:
    """Run the Tk event loop until ``until()`` or the timeout; False if the window is gone."""
    import tkinter as tk

    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        try:
            root.update()
        except tk.TclError:
            return False
        if until():
            return True
        time.sleep(0.01)
    return until()


@pytest.fixture(scope="session")
def image_folder(demo, tmp_path_factory):
    """200 small JPEGs from demo cam01 (frames repeated): a 6.7 s source at 30 fps."""
    import cv2

    folder = tmp_path_factory.mktemp("images")
    cap = cv2.VideoCapture(str(demo / "videos" / "cam01.mp4"))
    frames = []
    while len(frames) < 100:
        ok, img = cap.read()
        if not ok:
            break
        frames.append(cv2.resize(img, (270, 480), interpolation=cv2.INTER_AREA))
    cap.release()
    for i in range(200):
        cv2.imwrite(str(folder / f"f{i:04d}.jpg"), frames[i % len(frames)])
    return folder
