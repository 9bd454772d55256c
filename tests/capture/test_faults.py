"""The fault suite: a take attacked on purpose ends with a truthful status, its reason, the
right exit code and one line, and keeps what it had written.

Each case asserts what is kept, the ``session.json`` status and reason, the exit code and the
one-line message. Faults are real where the machine allows (a model file that is not one, a
damaged or truncated video, a second writer, ``kill -9``, a full tmpfs in
`test_session_integrity`); an exception inside a thread is raised by a source or listener
written for it, the parts a take is built from.
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import subprocess
import sys
import threading
import time

import cv2
import numpy as np
import pytest

from capture.consumer import Pairing, TakeConsumer
from capture.pipeline import Pipeline, PipelineSettings
from capture.producer import LocalProducer, ProducerSettings
from capture.recorder import RecorderOptions, SessionRecorder, prepare_folder
from iaso import cli, csvio
from iaso.cli import main
from iaso.errors import EXIT_INTERNAL, EXIT_USAGE, CameraError
from iaso.session import SessionInfo, SourceInfo, read_session_info
from iaso.sources import DeviceSource
from iaso.videofile import VideoFileSource
from tests.videos import damaged, encoded_video

HANG_S = 120  # a take that is not over by then hangs (the bug this suite pins)


def _cli(capsys, *argv):
    """(exit code, the last 'iaso' line of stderr, stdout)."""
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    said = capsys.readouterr()
    lines = [ln for ln in said.err.splitlines() if ln.startswith("iaso")]
    assert "Traceback" not in said.err
    return code, (lines[-1] if lines else ""), said.out


def _iaso(*argv, timeout_s: float = HANG_S) -> tuple[int, str]:
    """``iaso ARGV`` in its own process: (exit code, its one stderr line); fails, instead
    of hanging, if it does not end in ``timeout_s``."""
    env = dict(os.environ, GLOG_minloglevel="2")
    try:
        proc = subprocess.run([sys.executable, "-m", "iaso", *map(str, argv)], env=env,
                              capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        pytest.fail(f"iaso {argv[0]} did not end within {timeout_s} s (a hang)")
    lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("iaso")]
    assert "Traceback" not in proc.stderr and len(lines) <= 1, proc.stderr
    return proc.returncode, (lines[-1] if lines else "")


def _in_thread(fn, timeout_s: float = HANG_S):
    """Run ``fn`` on a thread; fail (not hang) if it does not return in ``timeout_s``.
    Returns what it returned or raised."""
    out: dict = {}

    def run():
        try:
            out["value"] = fn()
        except BaseException as err:
            out["error"] = err

    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(timeout_s)
    assert not t.is_alive(), f"the take did not end within {timeout_s} s (a hang)"
    return out


@pytest.fixture(scope="module")
def clip(tmp_path_factory):
    return encoded_video(tmp_path_factory.mktemp("clip") / "clip.mp4", 60, size=(160, 120))


@pytest.mark.parametrize("realtime", [False, True])
def test_a_pose_model_that_is_not_a_model_fails_the_take_at_once(capsys, tmp_path, clip,
                                                                 realtime):
    """--task-model given a file that is not a model: the pose worker raised, the take
    printed "0.0 fps" for ever. Now: exit 2, one line, the session says failed and why."""
    model = tmp_path / "pose.task"
    model.write_bytes(b"not a model")
    out = tmp_path / "take"
    code, line = _iaso("record", "--source", clip, "--task-model", model, "--out", out, "-q",
                       *(["--realtime"] if realtime else []))
    assert code == EXIT_USAGE
    assert line.startswith(f"iaso: error: {model}: not a MediaPipe pose .task model")
    info = read_session_info(out)
    assert info.status == "failed" and "not a MediaPipe pose .task model" in info.status_reason
    assert csvio.read_pose3d(out / "pose3d.csv").frame.size == 0  # what there is parses


def test_an_exception_in_a_listener_fails_the_take_exits_70_and_keeps_its_rows(capsys,
                                                                             tmp_path, clip):
    """Any exception on the take's thread (here a listener's, as a bug anywhere in the
    consuming side) ends it failed with the reason; the command says so in one line."""
    def listener(inst):
        if inst.frame == 20:
            raise ValueError("listener broke")

    out = tmp_path / "take"
    pipe = Pipeline([str(clip)], folder=out, listeners=[listener],
                    settings=PipelineSettings(classify=False))
    args = argparse.Namespace(func=lambda _: pipe.run() and 0, verbose=0)
    code = _in_thread(lambda: cli.run(args))["value"]
    err = capsys.readouterr().err
    assert code == EXIT_INTERNAL and err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith("iaso: internal error: ValueError: listener broke")
    info = read_session_info(out)
    assert info.status == "failed"
    assert info.status_reason == "ValueError: listener broke (an internal error)"
    assert 20 <= len(csvio.read_pose3d(out / "pose3d.csv")) <= 21  # up to the instant


def _one_source_take(src, out, realtime: bool, *, name: str, kind: str, spec: str) -> dict:
    """A single-camera take of ``src`` (opened here) recorded into ``out`` without video,
    through the real producer and consumer on a thread: its result (``error`` if any)."""
    src.open()
    info = SessionInfo(sources=[SourceInfo(0, name, kind, spec, src.fps, *src.size)],
                       mode="single", world_frame="test", up_axis="-y",
                       start_unix=0.0, start_iso="")
    prepare_folder(out)
    recorder = SessionRecorder(out, info, [src.size], [src.fps],
                               RecorderOptions(write_video=False))
    consumer = TakeConsumer(info, fuser=None, recorder=recorder)
    producer = LocalProducer([src], ProducerSettings(realtime=realtime), threading.Event())
    try:
        return _in_thread(lambda: producer.take(consumer, Pairing(0.5 / src.fps, src.fps,
                                                                  live=realtime)))
    finally:
        src.close()


class _BreaksAt(VideoFileSource):
    """A video file whose reading raises a non-project error at frame ``at`` (a driver bug)."""

    def __init__(self, spec: str, camera: int, at: int):
        super().__init__(spec, camera)
        self.at = at

    def _grab(self):
        if self._index == self.at:
            raise RuntimeError("driver crashed")
        return super()._grab()


@pytest.mark.parametrize("realtime", [False, True])  # read by the pose worker / a reader thread
def test_an_exception_in_a_source_thread_fails_the_take(tmp_path, clip, realtime):
    out = tmp_path / "take"
    src = _BreaksAt(str(clip), 0, at=30)
    result = _one_source_take(src, out, realtime, name="clip", kind="video", spec=str(clip))
    assert isinstance(result["error"], RuntimeError)
    info = read_session_info(out)
    assert info.status == "failed"
    assert info.status_reason == "RuntimeError: driver crashed (an internal error)"
    assert len(csvio.read_pose2d(out / "pose2d_cam0.csv")) <= 30


class _UnpluggedAt(DeviceSource):
    """A camera device read by OpenCV whose frames stop after ``frames`` (unplugged): its
    capture is OpenCV's of a clip that long, since the test machine has no camera."""

    def __init__(self, frames: int, tmp_path):
        super().__init__("0", 0)
        self._file = encoded_video(tmp_path / "camera.mp4", frames, size=(160, 120))

    def open(self) -> None:
        self._cap = cv2.VideoCapture(str(self._file))
        ok, self._first = self._cap.read()
        assert ok
        self.size, self.fps = (160, 120), 30.0


def test_a_camera_that_stops_delivering_mid_take_fails_it_naming_the_camera_and_time(
        tmp_path):
    out = tmp_path / "take"
    src = _UnpluggedAt(30, tmp_path)
    result = _one_source_take(src, out, True, name="0", kind="device", spec="0")
    assert isinstance(result.get("error"), CameraError), result
    assert re.fullmatch(r"camera 0: stopped delivering frames at \d+\.\d s of the take, after "
                        r"30 frames", str(result["error"]))
    info = read_session_info(out)
    assert info.status == "failed" and info.status_reason == str(result["error"])
    assert len(csvio.read_pose2d(out / "pose2d_cam0.csv")) <= 30


def test_two_iaso_record_started_together_into_one_folder_give_one_take(tmp_path, clip):
    """Both used to print "take complete", with one pose3d.csv of interleaved rows. Two real
    processes: one records, the other is refused in one line (exit 2), whichever order the
    lock decides; the take left is one whole take."""
    out = tmp_path / "take"
    env = dict(os.environ, GLOG_minloglevel="2")
    cmd = [sys.executable, "-m", "iaso", "record", "--source", str(clip), "--out", str(out),
           "--no-classify", "-q"]
    procs = [subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True) for _ in range(2)]
    said = [p.communicate(timeout=HANG_S) for p in procs]
    codes = sorted(p.returncode for p in procs)
    assert codes == [0, EXIT_USAGE], said
    refused = next(err for p, (_, err) in zip(procs, said, strict=True) if p.returncode)
    lines = [ln for ln in refused.splitlines() if ln.startswith("iaso")]
    assert len(lines) == 1 and "Traceback" not in refused
    assert re.fullmatch(rf"iaso: error: {re.escape(str(out))}: (another take is being written "
                        r"into it \(iaso record, pid \d+ .*\); choose another --out or wait "
                        r"for it to end|already holds a session; choose another --out or pass "
                        r"--overwrite)", lines[0])
    info = read_session_info(out)
    assert info.status == "complete" and info.frames_3d == 60
    rows = csvio.read_pose3d(out / "pose3d.csv")
    assert list(rows.frame) == list(range(60))  # one take's rows, none interleaved
    assert list(csvio.read_pose2d(out / "pose2d_cam0.csv").frame) == list(range(60))


def test_a_take_stopped_by_its_frame_limit_or_ctrl_c_says_stopped_and_why(tmp_path):
    """#20 item 2: 'stopped' (Ctrl-C, --max-frames, --duration) is not 'complete', and the
    reason is beside it. Real processes: a 20 s realtime take sent SIGINT once its rows
    start, and one cut at 20 instants."""
    from iaso.session import STOPPED_ON_REQUEST

    long = encoded_video(tmp_path / "long.mp4", 600, size=(160, 120))
    code, line = _iaso("record", "--source", long, "--out", tmp_path / "cut", "--max-frames",
                       20, "--no-classify", "-q")
    assert code == 0 and line == ""
    info = read_session_info(tmp_path / "cut")
    assert info.status == "stopped" and info.status_reason == "frame limit reached (20 instants)"
    assert len(csvio.read_pose3d(tmp_path / "cut" / "pose3d.csv")) == 20

    out = tmp_path / "ctrl-c"
    env = dict(os.environ, GLOG_minloglevel="2")
    proc = subprocess.Popen([sys.executable, "-m", "iaso", "record", "--realtime", "--source",
                             str(long), "--out", str(out), "--no-classify", "-q"], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + HANG_S
    while not (out / "pose3d.csv").is_file() or len(
            (out / "pose3d.csv").read_text().splitlines()) < 5:
        assert proc.poll() is None and time.monotonic() < deadline, proc.stderr
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=HANG_S)
    assert proc.returncode == 0 and "Traceback" not in err
    info = read_session_info(out)
    assert info.status == "stopped" and info.status_reason == STOPPED_ON_REQUEST
    rows = csvio.read_pose3d(out / "pose3d.csv")
    assert 5 <= len(rows) == info.frames_3d < 600


def test_a_damaged_source_is_read_past_the_damage_and_the_loss_said(capsys, tmp_path):
    """200 kB of bad bytes mid-file used to end the take at 47 % with exit 0 and one
    warning; now every frame that decodes is recorded and the loss is in session.json."""
    whole = encoded_video(tmp_path / "whole.mp4", 300, bframes=2, size=(160, 120))
    bad = damaged(whole, tmp_path / "bad.mp4")
    out = tmp_path / "take"
    code, _, said = _cli(capsys, "record", "--source", bad, "--out", out, "--no-classify")
    assert code == 0
    info = read_session_info(out)
    cam = info.sources[0]
    assert info.status == "complete" and 200 < cam.frames < 300
    assert cam.frames_lost == 300 - cam.frames and cam.video == "encoded"
    assert f"{cam.frames} frames, 0 dropped, 0 unpaired, {cam.frames_lost} could not be read " \
           "(damaged file)" in said
    assert f"{cam.name}: {cam.frames_lost} frames could not be read (damaged file); the " \
           "take holds the others" in info.warnings  # beside the single camera's own


@pytest.mark.parametrize("how", ["garbage", "truncated"])
def test_a_file_that_is_not_a_video_is_refused_before_anything_is_written(capsys, tmp_path,
                                                                         clip, how):
    bad = tmp_path / "bad.mp4"
    data = clip.read_bytes()
    bad.write_bytes(b"\x00garbage" * 1000 if how == "garbage" else data[: len(data) // 2])
    out = tmp_path / "take"
    code, line, _ = _cli(capsys, "record", "--source", bad, "--out", out)
    assert code == EXIT_USAGE and line == f"iaso: error: {bad}: cannot be decoded as video"
    assert not out.exists()


def test_a_video_whose_time_stamps_go_back_is_recorded_without_them(capsys, tmp_path):
    """A corrupt source's time stamps (OneEuroFilter: time stamps must increase, a traceback
    and "complete"): the frame out of order is dropped and counted."""
    from tests.videos import remuxed

    whole = encoded_video(tmp_path / "whole.mp4", 60, gop=1, size=(160, 120))
    dup = remuxed(whole, tmp_path / "dup.mp4",
                  pts_dts=lambda k: ((k + 1 if k != 40 else 40) * 512, k * 512))
    out = tmp_path / "take"
    code, _, _ = _cli(capsys, "record", "--source", dup, "--out", out)
    assert code == 0
    info = read_session_info(out)
    assert info.status == "complete" and info.sources[0].frames == 59
    assert info.sources[0].frames_lost == 1
    t = csvio.read_pose3d(out / "pose3d.csv").time_s
    assert len(t) == 59 and np.all(np.diff(t) > 0)
