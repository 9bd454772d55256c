"""Start-up of a take: what a live take imports, and the clock it is measured on."""

from __future__ import annotations

import subprocess
import sys
import time

from capture.latency import process_age_s

CHECK = """
import sys
from capture.pose import PoseEstimator
est = PoseEstimator()
est.open()
assert type(sys.modules["matplotlib.pyplot"]).__name__ == "Deferred", "pyplot was imported"
assert type(sys.modules["matplotlib"]).__name__ == "Deferred", "matplotlib was imported"
assert type(sys.modules["mediapipe.tasks"]).__name__ == "Deferred", "mediapipe.tasks imported"
assert "scipy.signal" not in sys.modules, "scipy.signal was imported"
import capture.pipeline, classifier.live  # everything a live take imports
assert "scipy.signal" not in sys.modules, "scipy.signal was imported by the take"
classifier.live.LivePostureClassifier(up_axis="+z")  # the default model, fitted
assert "sklearn" not in sys.modules, "the live posture model imported scikit-learn"
from iaso.rig import Camera
Camera("c", (640, 480), [[500, 0, 320], [0, 500, 240], [0, 0, 1]], rotation=[0.1, 2, 0]).projection
assert "scipy.spatial" not in sys.modules, "the camera model imported scipy.spatial"
assert type(sys.modules["matplotlib"]).__name__ == "Deferred", "the take imported matplotlib"
import analysis.report  # the TUG report brings the real matplotlib (iaso.lazy.real)
from matplotlib.colors import to_rgb
assert to_rgb("red") == (1.0, 0.0, 0.0)
assert type(sys.modules["matplotlib"]).__name__ == "module"
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
fig, ax = plt.subplots()  # the first use imports the real pyplot
from matplotlib.backends.backend_agg import FigureCanvasAgg
assert type(sys.modules["matplotlib.pyplot"]).__name__ == "module"
from iaso import lazy
lazy.real("mediapipe.tasks.python")  # as --task-model does before using the Tasks API
from mediapipe.tasks.python.vision import PoseLandmarker, RunningMode
assert RunningMode.VIDEO and PoseLandmarker.create_from_options
import mediapipe as mp
assert mp.tasks.vision.PoseLandmarker is PoseLandmarker
assert type(sys.modules["mediapipe.tasks"]).__name__ == "module"
est.close()
print("ok")
"""


def test_a_live_take_imports_neither_pyplot_nor_scipy_signal_nor_sklearn_until_used():
    out = subprocess.run([sys.executable, "-c", CHECK], capture_output=True, text=True,
                         env={"GLOG_minloglevel": "2", "MPLBACKEND": "Agg",
                              "PATH": "/usr/bin:/bin"}, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr[-2000:]


def test_the_process_age_counts_from_the_command():
    age = process_age_s()
    assert age is not None and 0 < age < time.monotonic() + 1
    child = subprocess.run([sys.executable, "-c", "from capture.latency import process_age_s;"
                            "print(process_age_s())"], capture_output=True, text=True,
                           timeout=60)
    assert 0 <= float(child.stdout) < 30  # a fresh process is young
