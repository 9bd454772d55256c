"""The take's consuming side, fed views projected from known 3D points through a synthetic rig
(no MediaPipe): instants, rows, limits, late views, failures, and no growth with the take."""

from __future__ import annotations

import gc
import json
import math
import time
import tracemalloc
from dataclasses import replace

import numpy as np
import pytest

from capture.consumer import Limits, Pairing, Sample, TakeConsumer
from capture.fusion import Fuser
from capture.recorder import RecorderOptions, SessionRecorder
from iaso import csvio
from iaso.session import SessionInfo, SessionStatus, SourceInfo
from tests.rigs import random_points, ring_rig

FPS = 30.0
RIG = ring_rig(2)


def _truth(k: int) -> np.ndarray:
    return random_points(33, seed=1) + np.array([0.01 * k, 0.0, 0.0])


def _view(cam: int, k: int, t_s: float | None = None) -> Sample:
    t = k / FPS if t_s is None else t_s
    uv = RIG.cameras[cam].project(_truth(k))
    kp = np.column_stack([uv, np.ones(33)])
    return Sample(cam, k, t, 1_765_540_000.0 + t, kp, np.full((33, 3), np.nan),
                  RIG.cameras[cam].size, t, t + 0.02)


def _info() -> SessionInfo:
    return SessionInfo(sources=[SourceInfo(i, c.name, "video", f"{c.name}.mp4", FPS, *c.size)
                                for i, c in enumerate(RIG.cameras)],
                       mode="multi", world_frame="synthetic", up_axis="+z", start_unix=0.0,
                       start_iso="")


def _consumer(folder=None, *, eager=False, live=False, limits=None, classifier=None,
              smooth=False, clock=None, coming=None):
    info = _info()
    recorder = None
    if folder is not None:
        recorder = SessionRecorder(folder, info, [c.size for c in RIG.cameras], [FPS] * 2,
                                   RecorderOptions(write_video=False))
    instants: list = []
    consumer = TakeConsumer(info, fuser=Fuser(RIG, 2, smooth=smooth), classifier=classifier,
                            recorder=recorder, listeners=[instants.append],
                            limits=limits or Limits(),
                            eager=eager, clock=clock or time.monotonic)
    consumer.start(Pairing(0.5 / FPS, FPS, live=live), coming)
    return consumer, instants


def _feed(consumer, frames: int, *, step_each: bool = True) -> bool:
    for k in range(frames):
        for cam in (0, 1):
            consumer.add(_view(cam, k))
        if step_each and not consumer.step():
            return False
    return True


def test_views_of_two_cameras_become_instants_with_the_known_3d(tmp_path):
    consumer, instants = _consumer(tmp_path)
    _feed(consumer, 20)
    consumer.end(0)
    consumer.end(1)
    consumer.step()
    assert consumer.finished
    quality = consumer.finish(SessionStatus.COMPLETE)
    assert [i.frame for i in instants] == list(range(20))
    np.testing.assert_allclose(np.stack([i.pose3d.points for i in instants]),
                               np.stack([_truth(k) for k in range(20)]), atol=1e-6)
    assert all(sorted(i.samples) == [0, 1] for i in instants)
    assert instants[3].unix_time_s == pytest.approx(1_765_540_000.0 + 3 / FPS)
    info = json.loads((tmp_path / "session.json").read_text())
    assert info["status"] == "complete" and info["frames_3d"] == 20
    assert info["duration_s"] == pytest.approx(19 / FPS)
    assert [s["frames"] for s in info["sources"]] == [20, 20]
    assert quality["share"]["multi_view"] == 1.0 and quality["frames"] == 20
    assert quality["reprojection_px"]["limb"]["median"] < 1e-3
    assert len(csvio.read_pose3d(tmp_path / "pose3d.csv")) == 20


def test_fusing_in_batches_or_one_by_one_writes_the_same_rows(tmp_path):
    """Files fuse 16 instants at a time, live takes and the robot's fuser one by one: the
    3D must be the same to the last bit (`iaso.dlt.SMALL`)."""
    rows, points = [], []
    for name, eager in (("batched", False), ("one_by_one", True)):
        folder = tmp_path / name
        folder.mkdir()
        consumer, instants = _consumer(folder, eager=eager, smooth=True)
        rng = np.random.default_rng(7)
        for k in range(40):
            for cam in (0, 1):
                v = _view(cam, k)
                noisy = v.keypoints.copy()
                noisy[:, :2] += rng.normal(0, 1.5, (33, 2))
                consumer.add(Sample(v.camera, v.index, v.time_s, v.unix_time_s, noisy,
                                    v.world, v.size, v.t_capture_s, v.t_pose_s))
            consumer.step()
        consumer.end(0)
        consumer.end(1)
        consumer.step()
        consumer.finish(SessionStatus.COMPLETE)
        rows.append((folder / "pose3d.csv").read_text())
        points.append(np.stack([i.pose3d.points for i in instants]))
    assert rows[0] == rows[1]
    assert np.array_equal(points[0], points[1], equal_nan=True)


def test_a_frame_limit_stops_the_take(tmp_path):
    consumer, instants = _consumer(tmp_path, limits=Limits(max_frames=5))
    assert not _feed(consumer, 20)
    consumer.finish(SessionStatus.STOPPED)
    assert len(instants) == 5
    info = json.loads((tmp_path / "session.json").read_text())
    assert info["status"] == "stopped" and info["frames_3d"] == 5


class _Clock:
    """A controllable ``time.monotonic``."""

    def __init__(self):
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def test_a_live_instant_does_not_wait_for_a_camera_that_is_behind():
    """Live: camera 1 falls silent; each of camera 0's instants goes out once it has waited
    the pairing tolerance, and camera 1's views of those instants, when they come, are late
    (counted, never paired backwards: the One-Euro filter needs increasing times)."""
    clock = _Clock()
    consumer, instants = _consumer(eager=True, live=True, smooth=True, clock=clock)
    for k in range(20):
        clock.now = 100.0 + k / FPS
        consumer.add(_view(0, k))
        consumer.step()
    assert len(instants) == 19  # frame 19 waits for camera 1 (not yet the tolerance)
    for k in range(10):  # camera 1 delivers its old frames
        consumer.add(_view(1, k))
        consumer.step()
    for k in range(20, 25):  # and then keeps up
        clock.now = 100.0 + k / FPS
        for cam in (0, 1):
            consumer.add(_view(cam, k))
        consumer.step()
    consumer.end(0)
    consumer.end(1)
    consumer.step()
    consumer.finish(SessionStatus.COMPLETE)
    times = [i.time_s for i in instants]
    assert times == sorted(times) and len(set(times)) == len(times) == 25
    assert consumer.sync.stats.late == [0, 10]
    assert [sorted(i.samples) for i in instants] == [[0]] * 20 + [[0, 1]] * 5
    assert consumer.info.sources[1].frames == 15  # late views are still counted and recorded


def test_a_live_instant_waits_for_a_view_being_estimated():
    """The pose worker of camera 1 has taken the frame of this moment: the instant waits for
    it (however long the estimation takes); when it took an older one, it does not."""
    clock = _Clock()
    taken = {1: -1.0}
    consumer, instants = _consumer(eager=True, live=True, clock=clock,
                                   coming=lambda cam: (taken[cam],))
    consumer.add(_view(0, 0))
    taken[1] = 0.0  # camera 1's worker estimates frame 0
    clock.now += 0.1
    consumer.step()
    assert instants == []
    consumer.add(_view(1, 0))
    consumer.step()
    assert [sorted(i.samples) for i in instants] == [[0, 1]]
    consumer.add(_view(0, 1))  # camera 1's worker is still on frame 0: not this moment
    clock.now += 0.5 / FPS + 1e-3
    consumer.step()
    assert [sorted(i.samples) for i in instants] == [[0, 1], [0]]


def test_a_stalled_camera_is_logged_with_its_time_and_kept_in_the_quality(caplog):
    clock = _Clock()
    consumer, instants = _consumer(eager=True, live=True, clock=clock)
    for k in range(120):  # 4 s at 30 fps; camera 1 silent from 1 s to 2.5 s
        clock.now = 100.0 + k / FPS
        consumer.add(_view(0, k))
        if not 30 <= k < 75:
            consumer.add(_view(1, k))
        consumer.step()
    quality = consumer.finish(SessionStatus.STOPPED)
    assert quality["stalls"] == [{"camera": "cam1", "at_s": pytest.approx(29 / FPS, abs=1e-3),
                                  "for_s": pytest.approx(46 / FPS, abs=1e-3)}]
    text = [r.getMessage() for r in caplog.records]
    assert any("camera cam1: no frame for 1.0 s, since 1.0 s into the take; going on with "
               "cam0" in t for t in text), text
    assert any("camera cam1 delivers again after 1.5 s" in t for t in text), text
    assert len(instants) >= 119


class _Broken:
    """A posture stage that fails on its 7th instant."""

    def __init__(self):
        self.calls = 0

    def update(self, points, t_s):
        self.calls += 1
        if self.calls == 7:
            raise ValueError("time stamps must increase")
        return "standing", 0.9


def test_an_error_in_a_stage_ends_the_take_failed_and_keeps_what_was_written(tmp_path):
    consumer, instants = _consumer(tmp_path, classifier=_Broken())
    _feed(consumer, 10, step_each=False)
    consumer.end(0)
    consumer.end(1)
    consumer.step()  # 10 instants pending (files fuse 16 at a time): nothing raised yet
    with pytest.raises(ValueError, match="time stamps must increase"):
        consumer.finish(SessionStatus.COMPLETE)
    info = json.loads((tmp_path / "session.json").read_text())
    assert info["status"] == "failed"
    assert len(instants) == 6 == info["frames_3d"]
    assert len(csvio.read_pose3d(tmp_path / "pose3d.csv")) == 6


def test_a_take_without_a_fuser_emits_its_instants_without_3d(tmp_path):
    """``iaso process``: pairing and 2D rows only; it triangulates the whole take after."""
    info = _info()
    recorder = SessionRecorder(tmp_path, info, [c.size for c in RIG.cameras], [FPS] * 2,
                               RecorderOptions(write_video=False))
    instants: list = []
    consumer = TakeConsumer(info, fuser=None, recorder=recorder, listeners=[instants.append])
    consumer.start(Pairing(0.5 / FPS, FPS, live=False))
    _feed(consumer, 8)
    consumer.end(0)
    consumer.end(1)
    consumer.step()
    assert consumer.finish(SessionStatus.COMPLETE) == {}
    assert len(instants) == 8 and np.isnan(instants[0].pose3d.points).all()
    assert instants[0].posture == "unknown" and math.isnan(instants[0].posture_confidence)
    assert len(csvio.read_pose2d(tmp_path / "pose2d_cam1.csv")) == 8


def test_nothing_grows_with_the_length_of_the_take(tmp_path):
    """An all-day take: the consumer keeps no per-instant history (quality, latencies and
    counts are accumulated), so 600 more instants cost no memory."""
    consumer, _ = _consumer(tmp_path, eager=True, live=True, smooth=True)
    consumer.listeners.clear()
    k = 0

    def run(n):
        nonlocal k
        for _ in range(n):
            for cam in (0, 1):
                consumer.add(_view(cam, k))
            consumer.step()
            k += 1

    run(100)  # every buffer and cache warmed up
    tracemalloc.start()
    run(200)
    gc.collect()
    held = tracemalloc.get_traced_memory()[0]
    run(600)
    gc.collect()
    grown = tracemalloc.get_traced_memory()[0] - held
    tracemalloc.stop()
    consumer.finish(SessionStatus.STOPPED)
    # the files' buffers and the periodic session.json vary by some 30 kB; a history of
    # the instants (the old take loop kept 1.6 kB each) would be 1 MB here
    assert grown < 64_000, f"{grown} bytes more after 600 more instants"
    assert consumer.quality.summary()["frames"] == 900


def test_without_keep_images_a_view_waiting_to_be_paired_holds_no_image(tmp_path):
    """``iaso process``: a camera running ahead leaves its views waiting in the pairing;
    their 1080p images (6 MB each) are let go once recorded, the landmarks kept."""
    from iaso.frames import Frame

    info = _info()
    recorder = SessionRecorder(tmp_path, info, [c.size for c in RIG.cameras], [FPS] * 2,
                               RecorderOptions(write_video=False))
    instants: list = []
    consumer = TakeConsumer(info, fuser=None, recorder=recorder, listeners=[instants.append],
                            keep_images=False)
    consumer.start(Pairing(0.5 / FPS, FPS, live=False))
    image = np.zeros((1080, 1920, 3), np.uint8)
    for k in range(20):  # camera 0 twenty frames ahead of camera 1
        view = _view(0, k)
        frame = Frame(0, k, view.time_s, view.t_capture_s, view.unix_time_s, image)
        consumer.add(replace(view, frame=frame))
    waiting = [s for q in consumer.sync._queues for _, s, _ in q]
    assert len(waiting) == 20 and all(s.frame is None for s in waiting)
    for k in range(20):
        consumer.add(_view(1, k))
    consumer.end(0)
    consumer.end(1)
    consumer.step()
    consumer.finish(SessionStatus.COMPLETE)
    assert len(instants) == 20 and all(s.frame is None for i in instants
                                       for s in i.samples.values())
    np.testing.assert_array_equal(instants[5].samples[0].keypoints, _view(0, 5).keypoints)
