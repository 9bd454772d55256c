"""Video files with known frames for the reader and recorder tests."""

from __future__ import annotations

import cv2
import numpy as np

from capture.video import VideoWriter

TIMES = [0.0, 1 / 30, 2 / 30, 5 / 30, 6 / 30, 7 / 30, 8 / 30]  # two frames missing


def striped_video(path, times=TIMES, size=(160, 120)):
    """Frame k: a BGR stripe 10 (k + 1) px wide over noise in the lower half, at ``times``."""
    rng = np.random.default_rng(3)
    with VideoWriter(path, size, 30) as w:
        for k, t in enumerate(times):
            img = np.zeros((size[1], size[0], 3), np.uint8)
            img[:, : 10 * (k + 1)] = (40, 120, 220)  # a BGR colour that is not grey
            img[size[1] // 2:] = rng.integers(0, 255, (size[1] - size[1] // 2, size[0], 3))
            w.write(img, t)
    return path


def opencv_frames(path):
    """Every frame OpenCV decodes from ``path`` (BGR)."""
    cap = cv2.VideoCapture(str(path))
    out = []
    while True:
        ok, img = cap.read()
        if not ok:
            return out
        out.append(img)
