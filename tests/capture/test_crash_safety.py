"""``kill -9`` in the middle of a take leaves files that parse and play up to the last second."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import cv2
import numpy as np
import pytest

from capture.video import VideoWriter
from iaso import csvio
from iaso.session import read_session_info

pytestmark = pytest.mark.slow


def _rows(path):
    try:
        return max(0, len(path.read_text().splitlines()) - 1)
    except FileNotFoundError:
        return 0


def _long_video(src, dst, seconds=20.0):
    """The 1.7 s demo clip played back and forth, half size, so a take lasts long enough."""
    cap = cv2.VideoCapture(str(src))
    frames = []
    while True:
        ok, img = cap.read()
        if not ok:
            break
        frames.append(cv2.resize(img, (540, 960)))
    loop = frames + frames[::-1]
    with VideoWriter(dst, (540, 960), 60) as w:
        for k in range(int(seconds * 60)):
            w.write(loop[k % len(loop)], k / 60)
    return dst


@pytest.fixture(scope="module")
def videos(demo, tmp_path_factory):
    """Two 20 s videos: a realtime take of them lasts 20 s however loaded the machine (the
    kill must land while it runs; at 8 s a loaded machine's take could end first)."""
    folder = tmp_path_factory.mktemp("long")
    return [_long_video(demo / "videos" / f"cam0{i}.mp4", folder / f"cam0{i}.mp4")
            for i in (1, 2)]


# Killed at three points (after 15, 30 and 45 rows of pose3d.csv: about 4 fps when loaded,
# up to 20 fps idle), so a point where one file is mid-write is not a lucky miss.
@pytest.mark.parametrize("rows_before_kill", [15, 30, 45])
def test_kill_9_mid_take(videos, tmp_path, rows_before_kill):
    out = tmp_path / "take"
    env = dict(os.environ, GLOG_minloglevel="2")
    cmd = [sys.executable, "-m", "iaso.cli", "record", "--realtime",
           "--source", str(videos[0]), "--source", str(videos[1]), "--out", str(out)]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while _rows(out / "pose3d.csv") < rows_before_kill and time.monotonic() < deadline:
            assert proc.poll() is None, "recording ended before it could be killed"
            time.sleep(0.05)
        time.sleep(1.2)  # let at least one one-second video fragment close
        assert proc.poll() is None, "recording ended before it could be killed"
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL

    assert json.loads((out / "session.json").read_text())["status"] == "recording"
    info = read_session_info(out)  # the next command to open it says so, and marks it
    assert info.status == "interrupted" and "no writer" in info.status_reason
    assert json.loads((out / "session.json").read_text())["status"] == "interrupted"
    assert not (out / "session.json.tmp").exists()
    t3 = csvio.read_pose3d(out / "pose3d.csv")
    assert len(t3) >= rows_before_kill
    for cam in (0, 1):
        t2 = csvio.read_pose2d(out / f"pose2d_cam{cam}.csv")
        cap = cv2.VideoCapture(str(out / f"cam{cam}.mp4"))
        assert cap.isOpened()
        times = []
        while True:
            ok, _ = cap.read()
            if not ok:
                break
            times.append(cap.get(cv2.CAP_PROP_POS_MSEC) / 1000 + info.sources[cam].video_start_s)
        assert times, f"cam{cam}.mp4 does not play after kill -9"
        # The video is the file's stream copied, every frame; each CSV row names its frame,
        # at that frame's time. Each of the two is at most about a second short of the other
        # (CSV flushes twice a second, video fragments close four times a second).
        inside = t2.frame < len(times)
        assert inside.sum() >= 10
        np.testing.assert_allclose(np.asarray(times)[t2.frame[inside]], t2.time_s[inside],
                                   atol=1e-3)
        # the video loses under a second of what the rows had (it may run ahead of them:
        # a loaded machine's pose estimation falls behind the video copy, losing nothing)
        assert times[-1] > t2.time_s[-1] - 1.0
