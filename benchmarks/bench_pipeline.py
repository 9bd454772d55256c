"""Pipeline throughput vs pose estimation alone, on the two demo videos, in the same run.

Pose alone: the frames decoded beforehand as the pipeline decodes them (RGB, PyAV) and held
in memory, through one MediaPipe instance per camera in two threads. ``iaso record`` offline:
`Pipeline` on the two video files (decode, pose, pairing, robust triangulation, One-Euro,
posture, CSV writing), without and with the video (copied from the files); steady-state rates
(frames after the first ``WARMUP`` over the time they took). "decode + pose only": the same
pipeline with no 3D, posture or files, i.e. what decoding the two 1080x1920 H.264 streams
alone leaves of pose alone.
``iaso process``: a session recorded from the two videos re-processed end to end (decode,
pose on every frame, then batch triangulation, refinement, smoothing, posture, CSVs), over
its whole run, against pose alone over the whole run on the same session's decoded frames.
Rounds are interleaved so all see the same machine load; the median round is reported.

Run: ``GLOG_minloglevel=2 .venv/bin/python benchmarks/bench_pipeline.py [--rounds 3]``
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

os.environ.setdefault("GLOG_minloglevel", "2")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from calibration.importers import qualisys
from capture.pipeline import Pipeline, PipelineSettings
from capture.pose import PoseEstimator, PoseSettings
from capture.samples import fetch_demo
from iaso.videofile import frames_rgb as decode

WARMUP = 10


def _rate(done_at: list[float]) -> float:
    """Steady-state frames per second from the completion times of frames 0..N-1."""
    return (len(done_at) - 1 - WARMUP) / (done_at[-1] - done_at[WARMUP])


def pose_alone(frames_per_cam: list[list], settings: PoseSettings | None = None) -> float:
    """Frame pairs (or frames, for one camera) per second of pose estimation alone, one
    estimator (``settings``: its model) per camera in its own thread."""
    done = [[0.0] * len(f) for f in frames_per_cam]

    def work(cam, frames):
        with PoseEstimator(settings) as est:
            for k, img in enumerate(frames):
                est.estimate(img, k / 60, channels="rgb")
                done[cam][k] = time.perf_counter()

    threads = [threading.Thread(target=work, args=(c, f)) for c, f in enumerate(frames_per_cam)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    return _rate([max(ts) for ts in zip(*done, strict=True)])  # a pair is done when both are


def end_to_end(videos: list[Path], rig, write_video: bool) -> float:
    """Steady-state pairs per second of `Pipeline` on the files."""
    done: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:
        pipe = Pipeline([str(v) for v in videos], rig=rig, folder=Path(tmp) / "take",
                        settings=PipelineSettings(write_video=write_video),
                        listeners=[lambda _inst: done.append(time.perf_counter())])
        pipe.run()
    return _rate(done)


def decode_and_pose(videos: list[Path]) -> float:
    """Steady-state pairs per second of the local producer into a consumer that pairs only
    (no 3D, posture or files): what decoding alone leaves of pose alone."""
    from capture.consumer import Pairing, TakeConsumer
    from capture.producer import LocalProducer, ProducerSettings
    from iaso.session import SessionInfo, SourceInfo
    from iaso.sources import open_source

    done: list[float] = []
    with contextlib.ExitStack() as stack:
        sources = [stack.enter_context(open_source(str(v), c)) for c, v in enumerate(videos)]
        info = SessionInfo([SourceInfo(c, s.name, s.kind, s.spec, s.fps, *s.size)
                            for c, s in enumerate(sources)], "multi", "", "+z", 0.0, "")
        consumer = TakeConsumer(info, fuser=None,
                                listeners=[lambda _inst: done.append(time.perf_counter())])
        LocalProducer(sources, ProducerSettings(), threading.Event()).take(
            consumer, Pairing(0.5 / 60, 60.0, live=False))
    return _rate(done)


def process(session: Path) -> float:
    """``iaso process`` on a recorded session: frames per second over its whole run (pose on
    every frame, then the batch triangulation, refinement, smoothing, posture, CSVs)."""
    from capture.process import process_session

    t = time.perf_counter()
    result = process_session(session)
    return result.frames / (time.perf_counter() - t)


def pose_alone_total(frames_per_cam: list[list]) -> float:
    """Pose alone over all frames, estimator start-up included (to compare with `process`)."""
    t = time.perf_counter()
    pose_alone(frames_per_cam)
    return len(frames_per_cam[0]) / (time.perf_counter() - t)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    logging.disable(logging.WARNING)  # the demo's 1080-vs-1088 crop warning, once per round
    demo = fetch_demo()
    videos = [demo / "videos" / "cam01.mp4", demo / "videos" / "cam02.mp4"]
    rig = qualisys.read(demo / "calibration" / "Calib.qca.txt")
    frames = [decode(v) for v in videos]
    tmp = tempfile.TemporaryDirectory()
    session = Path(tmp.name) / "take"
    Pipeline([str(v) for v in videos], rig=rig, folder=session).run()
    session_frames = [decode(session / f"cam{c}.mp4") for c in (0, 1)]
    results: dict[str, list[float]] = {
        "pose alone (steady state)": [], "decode + pose only (steady)": [],
        "record, no video (steady)": [],
        "record with video (steady)": [], "pose alone, whole run": [],
        "iaso process, whole run": []}
    for _ in range(args.rounds):
        results["pose alone (steady state)"].append(pose_alone(frames))
        results["decode + pose only (steady)"].append(decode_and_pose(videos))
        results["record, no video (steady)"].append(end_to_end(videos, rig, write_video=False))
        results["record with video (steady)"].append(end_to_end(videos, rig, write_video=True))
        results["pose alone, whole run"].append(pose_alone_total(session_frames))
        results["iaso process, whole run"].append(process(session))
    tmp.cleanup()
    print(f"demo cam01+cam02, {len(frames[0])} frame pairs of 1080x1920 (steady state: first "
          f"{WARMUP} not timed), {os.cpu_count()} cores, {args.rounds} interleaved rounds "
          f"(median), load average before: {os.getloadavg()[0]:.1f}")
    for name, vals in results.items():
        base = statistics.median(results["pose alone (steady state)" if "steady" in name
                                         else "pose alone, whole run"])
        med = statistics.median(vals)
        print(f"  {name:30s} {med:6.1f} frame pairs/s   ratio to pose alone {med / base:5.2f}"
              f"   (rounds: {', '.join(f'{v:.1f}' for v in vals)})")


if __name__ == "__main__":
    main()
