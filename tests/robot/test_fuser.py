"""The fuser node over real DDS (in-process peers): pairing, triangulation, bad peers, silence.

Camera peers publish keypoints projected from known 3D points through a synthetic rig, so the
fused 3D has a known answer; bad peers (unknown name, wrong frame size, wrong-sized arrays)
must each be logged once and dropped while the fuser goes on.
"""

from __future__ import annotations

import logging
import threading
import time

import numpy as np
import pytest

from capture.producer import TAKE_BLAS_THREADS
from robot import convert, msgs
from robot.dds import DdsLink
from robot.fuser_node import KEYPOINTS_TOPIC, FuserNode, FuserSettings
from tests.rigs import random_points, ring_rig
from tests.robot.wire import wait_matched
from tests.threads import blas_threads

N_FRAMES = 20
FPS = 30.0
UNIX0 = 1_765_540_000.0


def _truth(k: int) -> np.ndarray:
    return random_points(33, seed=1) + np.array([0.01 * k, 0.0, 0.0])


def _message(rig, cam: int, k: int, *, size=None, name=None) -> msgs.Keypoints2D:
    c = rig.cameras[cam]
    uv = c.project(_truth(k))
    kp = np.column_stack([uv, np.ones(33)])
    world = np.full((33, 3), np.nan)
    return convert.keypoints_message(name or c.name, k, k / FPS, msgs.TIME_MEDIA,
                                     UNIX0 + k / FPS, FPS, size or c.size, kp, world)


class _Records(logging.Handler):
    def __init__(self):
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record):
        self.messages.append(record.getMessage())


def _run_fuser(domain_id: int, prefix: str, rig, publish) -> tuple[list, object]:
    """A fuser node over DDS fed by ``publish(writer)``, then each of cam0 and cam1 ending:
    (instants, run summary)."""
    link = DdsLink(domain_id=domain_id, topic_prefix=prefix)
    instants: list = []
    node = FuserNode(rig, link, FuserSettings(silence_s=0.5, smooth=False, classify=False,
                                              until_end=True), listeners=[instants.append])
    out: dict = {}
    peer = DdsLink(domain_id=domain_id, topic_prefix=prefix)
    w = peer.writer(KEYPOINTS_TOPIC, msgs.Keypoints2D, depth=256)
    thread = threading.Thread(target=lambda: out.setdefault("summary", node.run()))
    thread.start()
    wait_matched(w)
    publish(w)
    for cam in (0, 1):
        w.write(convert.end_of_stream_message(rig.names[cam], UNIX0, msgs.TIME_MEDIA, FPS,
                                              rig.cameras[cam].size))
    thread.join(timeout=20)
    peer.close()
    link.close()
    assert not thread.is_alive(), "the fuser did not stop after every camera ended"
    return instants, out["summary"]


@pytest.fixture(scope="module")
def fused(domain_id):
    """Run the scenario once; returns (instants, summary, warning messages)."""
    records = _Records()
    logging.getLogger("robot").addHandler(records)
    rig = ring_rig(3)

    def publish(w) -> None:
        for k in range(N_FRAMES):
            for cam in (0, 1, 2) if k < 10 else (0, 1):
                w.write(_message(rig, cam, k))
            if k == 3:
                for _ in range(3):
                    w.write(_message(rig, 0, k, name="camX"))
                w.write(_message(rig, 1, k, size=(640, 480)))
                bad = _message(rig, 0, k)
                bad.keypoints = bad.keypoints[:66]
                w.write(bad)
            time.sleep(0.1 if k >= 10 else 0.01)

    try:
        instants, summary = _run_fuser(domain_id, "/fuser_test", rig, publish)
    finally:
        logging.getLogger("robot").removeHandler(records)
    return instants, summary, records.messages


def test_fused_3d_has_the_known_answer(fused):
    instants, summary, _log = fused
    assert summary.frames_3d == N_FRAMES == len(instants)
    p = np.stack([i.pose3d.points for i in instants])
    n = np.stack([i.pose3d.ncams for i in instants])
    assert [i.unix_time_s for i in instants] == pytest.approx(
        [UNIX0 + k / FPS for k in range(N_FRAMES)], abs=1e-6)
    truth = np.stack([_truth(k) for k in range(N_FRAMES)])
    np.testing.assert_allclose(p, truth, atol=1e-6)
    # all three cameras while cam2 speaks, cam0 + cam1 after (views the robust
    # triangulation sets aside for a landmark are its own business)
    assert (n[:10].max(axis=1) == 3).all() and (n[10:].max(axis=1) == 2).all()


def test_bad_peers_are_logged_once_and_dropped(fused):
    _node, summary, text = fused
    robot = summary.info.extra["robot"]
    assert robot["unknown_cameras"] == {"camX": 3}
    assert robot["dropped"] == {"cam0": 1, "cam1": 1}
    assert sum("'camX' is not in the calibration" in t for t in text) == 1
    assert sum("640x480" in t and "expects 1280x720" in t for t in text) == 1
    assert sum("must hold 99 values (33 x 3), got 66" in t for t in text) == 1


def test_a_silent_camera_is_reported_and_the_others_go_on(fused):
    _node, summary, text = fused
    robot = summary.info.extra["robot"]
    assert robot["silent"] == ["cam2"] and robot["ended"] == ["cam0", "cam1"]
    assert sum("camera cam2 silent" in t and "going on with cam0, cam1" in t
               for t in text) == 1
    assert summary.info.settings["sync_tolerance_s"] == pytest.approx(0.5 / FPS)


def test_cameras_out_of_sync_are_aligned_in_time(domain_id):
    """cam1 exposes 12 ms after cam0 (two machines' free-running cameras): its view is moved
    back to the instant from its previous frame, so the 3D is the truth at cam0's time."""
    rig = ring_rig(2, distortion=False)

    def publish(w) -> None:
        for k in range(8):
            for cam, late_s in ((0, 0.0), (1, 0.012)):
                c = rig.cameras[cam]
                t = k / FPS + late_s
                uv = c.project(_truth(t * FPS))
                w.write(convert.keypoints_message(
                    c.name, k, t, msgs.TIME_MEDIA, UNIX0 + t, FPS, c.size,
                    np.column_stack([uv, np.ones(33)]), np.full((33, 3), np.nan)))
            time.sleep(0.01)

    instants, _ = _run_fuser(domain_id, "/fuser_sync", rig, publish)
    p = np.stack([i.pose3d.points for i in instants])
    truth = np.stack([_truth(k) for k in range(8)])
    err = np.linalg.norm(p - truth, axis=-1)
    assert len(instants) == 8
    assert np.median(err[0]) > 1e-3  # the first instant: cam1 has no frame before it
    assert err[1:].max() < 1e-4  # 3.6 mm of motion between the views, aligned away


def test_the_fuser_computes_on_one_blas_thread_while_it_runs(domain_id):
    """As a local take (`capture.producer.take_blas_threads`): BLAS's worker threads would
    spin beside the camera nodes on the same machine; the pool is given back after."""
    rig = ring_rig(2)
    before = blas_threads()
    during: list[dict[str, int]] = []

    def publish(w) -> None:
        for k in range(6):
            for cam in (0, 1):
                w.write(_message(rig, cam, k))
            time.sleep(0.02)
        during.append(blas_threads())

    instants, _ = _run_fuser(domain_id, "/fuser_blas", rig, publish)
    assert len(instants) == 6
    assert set(during[0].values()) == {TAKE_BLAS_THREADS}
    after = blas_threads()
    assert {k: after[k] for k in before} == before
