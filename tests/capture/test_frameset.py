"""Live cameras: a free pose worker takes its camera's newest frame, as sets of frames of one
moment (`capture.frameset.LatestFrames`)."""

from __future__ import annotations

import queue
import threading
import time

import numpy as np
import pytest

from capture.frameset import SET_PACE, LatestFrames, SampleGrid
from capture.workers import EndOfStream, SourceReader
from iaso.frames import Frame
from iaso.videofile import VideoFileSource
from tests.videos import encoded_video

FPS = 30.0


def _frame(cam: int, k: int, t: float, unix_s: float | None = None) -> Frame:
    return Frame(cam, k, t, t, t if unix_s is None else unix_s, np.zeros((2, 2, 3), np.uint8))


def _two_workers_at_120_fps(board: LatestFrames, estimate_s, start_s=(0.0, 0.0),
                            frames: int = 240, late_s=(0.0, 0.0),
                            delivered=lambda cam, k: True) -> dict[int, list[Frame]]:
    """Two cameras at 120 fps feeding ``board`` for ``frames`` frames, each with a worker
    taking from it and estimating for ``estimate_s(cam, n)`` seconds (its n-th frame),
    starting after ``start_s[cam]``; camera ``cam``'s reader delivers each frame
    ``late_s[cam]`` after its moment (a decoder behind), and only the frames ``k`` for which
    ``delivered(cam, k)``: what each worker took."""
    taken: dict[int, list[Frame]] = {0: [], 1: []}

    def worker(cam):
        time.sleep(start_s[cam])
        while True:
            try:
                item = board.take(cam, timeout=2.0)
            except queue.Empty:  # a camera that delivers nothing for a while
                continue
            if isinstance(item, EndOfStream):
                return
            taken[cam].append(item)
            time.sleep(estimate_s(cam, len(taken[cam])))  # estimating

    threads = [threading.Thread(target=worker, args=(c,)) for c in (0, 1)]
    for t in threads:
        t.start()
    t0 = time.monotonic()
    for due, cam, k in sorted((k / 120 + late_s[cam], cam, k) for k in range(frames)
                              for cam in (0, 1) if delivered(cam, k)):
        time.sleep(max(0.0, t0 + due - time.monotonic()))
        board.put(_frame(cam, k, k / 120))
    for cam in (0, 1):
        board.end(EndOfStream(cam))
    for t in threads:
        t.join(timeout=5)
    return taken


def test_a_free_worker_takes_the_newest_frame_and_the_others_are_dropped():
    board = LatestFrames(1, 0.5 / FPS)
    for k in range(5):
        board.put(_frame(0, k, k / FPS))
    assert board.take(0).index == 4
    assert board.dropped == [4]  # two pushed out by newer ones, then the two older kept
    board.put(_frame(0, 5, 5 / FPS))
    assert board.take(0).index == 5 and board.coming(0)[0] == 5 / FPS
    with pytest.raises(queue.Empty):
        board.take(0, timeout=0.01)


def test_the_other_cameras_frame_of_the_moment_is_set_aside_for_its_worker():
    """Camera 1 exposes 7 ms after camera 0. Worker 0 opens a set at its newest frame;
    camera 1's frame of that moment is kept for worker 1, even once newer ones have come,
    and the pairing is told it is coming."""
    board = LatestFrames(2, 0.5 / FPS)
    for k in range(3):
        board.put(_frame(0, k, k / FPS))
        board.put(_frame(1, k, k / FPS + 0.007))
    assert board.take(0).index == 2
    assert board.coming(1)[1] == pytest.approx(2 / FPS + 0.007)
    for k in (3, 4, 5):
        board.put(_frame(1, k, k / FPS + 0.007))
    assert board.take(1).index == 2  # the set's frame, not its newest (5)
    assert board.dropped == [2, 2]
    assert board.take(1).index == 5  # then its newest, in a set of its own


def test_every_frame_is_estimated_or_dropped_and_workers_fall_into_step():
    """Two workers estimating in 12 ms (cameras at 120 fps: both must drop), the second
    starting 5 ms after the first: the first waits for it and from then on they estimate
    the same moments."""
    board = LatestFrames(2, 0.5 / 120)
    taken = _two_workers_at_120_fps(board, lambda cam, n: 0.012, start_s=(0.0, 0.005))
    for cam in (0, 1):
        got = [f.index for f in taken[cam]]
        assert got == sorted(got) and len(set(got)) == len(got)
        assert len(got) + board.dropped[cam] == 240
        assert len(got) > 60  # not held back: about 1 / 12 ms, less the waits
    same = {f.index for f in taken[0]} & {f.index for f in taken[1]}
    assert len(same) >= 0.8 * min(len(taken[0]), len(taken[1]))


def test_sets_are_paced_to_leave_the_machine_room():
    """Workers estimating in 12 ms get a set no sooner than `SET_PACE` times that after
    the one before (the readers and the fusion of the instant get the cores in between),
    and the views still all pair."""
    board = LatestFrames(2, 0.5 / 120)
    opened: list[float] = []

    class Watched:  # the board, with the moments worker 0 got its frames
        def take(self, cam, timeout=None):
            item = board.take(cam, timeout)
            if cam == 0 and not isinstance(item, EndOfStream):
                opened.append(time.monotonic())
            return item

        def put(self, frame):
            board.put(frame)

        def end(self, marker):
            board.end(marker)

    taken = _two_workers_at_120_fps(Watched(), lambda cam, n: 0.012)
    gaps = np.diff(opened)
    assert np.median(gaps) >= 0.95 * SET_PACE * 0.012
    assert len(taken[0]) >= 0.7 * 2.0 / (SET_PACE * 0.012 + 1 / 120)  # not held back more
    same = {f.index for f in taken[0]} & {f.index for f in taken[1]}
    assert len(same) >= 0.9 * max(len(taken[0]), len(taken[1]))


def test_the_end_marker_comes_after_the_frames():
    board = LatestFrames(1, 0.01)
    board.put(_frame(0, 0, 0.0))
    board.end(EndOfStream(0))
    assert board.take(0).index == 0
    assert isinstance(board.take(0), EndOfStream)
    assert isinstance(board.take(0, timeout=0.01), EndOfStream)


def test_workers_whose_estimation_times_vary_stay_in_step():
    """Estimation times that vary from frame to frame (8-20 ms, and one in ten 45 ms, as
    on a loaded machine), cameras at 120 fps: the workers still estimate the same moments,
    so every view pairs (a worker that ran ahead left views that paired with nothing)."""
    board = LatestFrames(2, 0.5 / 120)
    rng = np.random.default_rng(7)
    pauses = rng.uniform(0.008, 0.020, size=(2, 400))
    pauses[rng.random((2, 400)) < 0.1] = 0.045

    got = _two_workers_at_120_fps(board, lambda cam, n: pauses[cam, n % 400])
    taken = {cam: [f.index for f in frames] for cam, frames in got.items()}
    same = set(taken[0]) & set(taken[1])
    assert len(taken[0]) > 40 and len(taken[1]) > 40
    assert len(same) >= 0.95 * max(len(taken[0]), len(taken[1]))


def test_a_camera_whose_frames_come_late_is_not_starved():
    """Camera 1's reader delivers every frame 150 ms after its moment (a decoder behind on
    a busy machine, as seen with two 1080x1920 files played as cameras), workers estimating
    in 30 ms. Worker 0 used to open set after set at its newest moment, whose camera-1 frame
    had not come yet: camera 1 estimated nothing for seconds (a stall of 7.9 s in an 8.3 s
    take). Now the set waits for the late frame, and the views pair (worker 0 estimates alone
only until camera 1's first frame comes)."""
    board = LatestFrames(2, 0.5 / 120)
    got = _two_workers_at_120_fps(board, lambda cam, n: 0.030, frames=360,
                                  late_s=(0.0, 0.150))
    taken = {cam: [f.index for f in frames] for cam, frames in got.items()}
    for cam in (0, 1):
        assert taken[cam] == sorted(taken[cam]) and len(set(taken[cam])) == len(taken[cam])
        assert len(taken[cam]) + board.dropped[cam] == 360
    assert len(taken[1]) >= 10  # before: none
    # from camera 1's first frame (of moment 18, 150 ms in) on, the views pair
    ahead = [k for k in taken[0] if k >= 18]
    same = set(ahead) & set(taken[1])
    assert len(same) >= 0.9 * max(len(ahead), len(taken[1]))


def test_a_camera_that_stalls_is_not_waited_for():
    """Camera 1 delivers nothing after its first 0.5 s (a stall): worker 0, estimating in
    10 ms, goes on taking its newest frame about every other frame, as alone; the sets it
    opens wait for camera 1's frame only while camera 1 is less than `PENDING_WAIT_S`
    behind."""
    board = LatestFrames(2, 0.5 / 120)
    got = _two_workers_at_120_fps(board, lambda cam, n: 0.010, frames=360,
                                  delivered=lambda cam, k: cam == 0 or k < 60)
    after = [f.index for f in got[0] if f.index >= 60]
    assert len(after) >= 100  # of 300 frames in 2.5 s; a 0.3 s wait per set would give 8
    assert len(got[0]) + board.dropped[0] == 360


def _camera_node(board: LatestFrames, estimate_s: float, frames: int = 240,
                 time_origin_s: float = 0.0, unix_origin_s: float | None = None) -> list[int]:
    """One camera at 120 fps into ``board`` (a camera node's), its worker estimating for
    ``estimate_s``: the indices it took. Frame ``k`` is at ``time_origin_s + k / 120`` on
    the node's own time line and, given ``unix_origin_s``, at ``unix_origin_s + k / 120``
    on the wall clock."""
    taken: list[int] = []

    def worker():
        while not isinstance(item := board.take(0), EndOfStream):
            taken.append(item.index)
            time.sleep(estimate_s)

    thread = threading.Thread(target=worker)
    thread.start()
    t0 = time.monotonic()
    for k in range(frames):
        time.sleep(max(0.0, t0 + k / 120 - time.monotonic()))
        board.put(_frame(0, k, time_origin_s + k / 120,
                         None if unix_origin_s is None else unix_origin_s + k / 120))
    board.end(EndOfStream(0))
    thread.join(timeout=5)
    assert not thread.is_alive()  # the end marker came, though no frame reached a new tick
    return taken


def test_camera_nodes_of_different_speeds_estimate_the_same_moments():
    """Two camera nodes (one camera each, no shared worker to keep in step with) on a
    120 Hz grid of their files' media time: the one estimating in 20 ms takes every 4th
    tick, the one estimating in 45 ms every 8th, so every moment the slower estimates the
    faster estimates too, and the fuser pairs them. Without the grid, each took its newest
    frame whenever free, and few of their moments met."""
    got = {}

    def node(name, estimate_s, grid):
        board = LatestFrames(1, 0.5 / 120, grid=SampleGrid(120.0) if grid else None)
        got[name] = (_camera_node(board, estimate_s), board)

    for grid in (True, False):
        threads = [threading.Thread(target=node, args=(n, e, grid))
                   for n, e in (("fast", 0.020), ("slow", 0.045))]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        (fast, fast_board), (slow, slow_board) = got["fast"], got["slow"]
        met = len(set(fast) & set(slow)) / len(slow)
        if not grid:
            assert met < 0.6  # what the nodes did before
            continue
        assert (fast_board.stride, slow_board.stride) == (4, 8)
        assert met >= 0.9
        assert sum(k % 8 == 0 for k in slow) >= 0.9 * len(slow)  # the ticks of its stride
        assert len(slow) >= 15 and len(fast) >= 35  # 2 s: not held back more than a stride


def test_a_grid_on_the_wall_clock_meets_nodes_whose_time_lines_differ():
    """Live cameras on two machines: each node's session clock starts when it starts (its
    frames' ``time_s`` differ by 3.7 s), their wall clocks agree; on the wall-clock grid
    both estimate the same moments."""
    unix0 = 1_797_000_000.0
    taken = [_camera_node(LatestFrames(1, 0.5 / 120, grid=SampleGrid(120.0, wall=True)),
                          0.020, frames=120, time_origin_s=origin, unix_origin_s=unix0)
             for origin in (0.0, -3.7)]
    assert len(set(taken[0]) & set(taken[1])) >= 0.8 * max(map(len, taken))


def test_a_sample_grid_is_for_one_camera():
    with pytest.raises(ValueError, match="one camera per process"):
        LatestFrames(2, 0.01, grid=SampleGrid(60.0))
    with pytest.raises(ValueError, match="positive number, got 0"):
        SampleGrid(0.0)


def test_a_file_played_as_a_camera_starts_at_the_time_asked(tmp_path):
    """``iaso node camera --start-at``: camera nodes playing files start together, so
    their same moments come at the same time (files pair on media time: a node started
    0.5 s late made every instant wait 0.5 s for its view)."""
    path = encoded_video(tmp_path / "v.mp4", 10)
    board = LatestFrames(1, 0.5 / 30)
    start = time.time() + 0.4
    with VideoFileSource(str(path), 0) as src:
        reader = SourceReader(src, board, threading.Event(), realtime=True, start_unix=start)
        reader.start()
        first = board.take(0, timeout=5.0)
        reader.join(timeout=5)
    assert first.index == 0
    assert start <= first.unix_time_s < start + 0.1
