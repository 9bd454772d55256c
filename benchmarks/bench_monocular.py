"""The single-camera path's cost: per frame offline and live, and what it takes from a
live single-camera take's throughput.

* Offline (``iaso process``'s `monocular.take.process_monocular`): milliseconds per frame
  of the whole path and of its steps (placement, floor, skeleton fit), on the office clip's
  MediaPipe landmarks (187 frames, 20 fps) and on a synthetic minute (1800 frames, 30 fps:
  the fit's windows keep the cost per frame flat).
* Live (`monocular.live.LiveMonocular.update`, one instant at a time, floor refits
  included): milliseconds per instant on the same landmarks.
* Throughput: `capture.pipeline.Pipeline` on one video file read as fast as possible
  (decode, pose, 3D, posture, CSVs), camera 0 in its room frame (the fit) against
  MediaPipe's hip-centred world landmarks (``--hip-centred``: no fit), steady-state frames
  per second; rounds interleaved, medians reported, with their ratio (the target: >= 0.9);
  and the room frame scaled to the person's height (``--height-m``: `monocular.stature`).

Run: ``GLOG_minloglevel=2 .venv/bin/python benchmarks/bench_monocular.py [--rounds 3]``
"""

from __future__ import annotations

import argparse
import contextlib
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("GLOG_minloglevel", "2")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

from capture.pipeline import Pipeline, PipelineSettings
from iaso.paths import SHARED_DATA
from iaso.rig import Camera
from monocular.camera import MonoCamera, assumed_camera
from monocular.floor import FloorError, fit_floor
from monocular.live import LiveMonocular, LiveSettings
from monocular.placement import place_body
from monocular.skeleton_fit import fit_skeleton, take_bone_lengths
from monocular.take import process_monocular

WARMUP = 10
HEIGHT_M = 1.70  # a person's height, for the variants that scale to it
OFFICE = SHARED_DATA / "sitstand_office" / "cam0.mp4"


def _ms(seconds: float, frames: int) -> str:
    return f"{1000 * seconds / frames:6.2f} ms/frame"


def office_landmarks():
    from capture.pose import estimate_video

    v = estimate_video(OFFICE)
    return v.keypoints, v.world, 20.0, assumed_camera("cam0", (720, 720), 44.0)


def synthetic_minute():
    from tests.monocular.synthetic import camera, observe, skeleton, walk

    cam = camera()
    kp, wl = observe(cam, skeleton(walk(seconds=60.0, fps=30.0)), depth_noise_m=0.04,
                     pixel_noise=1.0)
    return kp, wl, 30.0, MonoCamera(Camera(cam.name, cam.size, cam.matrix), "synthetic", False)


def offline(name: str, kp, wl, fps: float, cam: MonoCamera) -> None:
    F = len(kp)
    t0 = time.perf_counter()
    process_monocular(kp, wl, cam, fps)
    whole = time.perf_counter() - t0
    px = cam.camera.undistort_points(kp[..., :2])
    t0 = time.perf_counter()
    placement = place_body(wl, px, kp[..., 2], cam.camera.matrix)
    t_place = time.perf_counter() - t0
    placed = placement.apply(wl)
    t0 = time.perf_counter()
    with contextlib.suppress(FloorError):  # a take without a floor still times the rest
        fit_floor(placed, fps)
    t_floor = time.perf_counter() - t0
    root = np.nan_to_num(placed[:, [23, 24], 2].mean(axis=1), nan=3.0)
    t0 = time.perf_counter()
    lengths = take_bone_lengths(px, kp[..., 2], placed, cam.camera.matrix)
    fit_skeleton(px, kp[..., 2], placed, root, cam.camera.matrix, fps, lengths)
    t_fit = time.perf_counter() - t0
    print(f"offline, {name} ({F} frames): whole path {_ms(whole, F)}; placement "
          f"{_ms(t_place, F)}, floor {_ms(t_floor, F)}, skeleton fit {_ms(t_fit, F)}")


def live(name: str, kp, wl, fps: float, cam: MonoCamera,
         settings: LiveSettings | None = None) -> None:
    mono = LiveMonocular(cam, settings)
    times = []
    for f in range(len(kp)):
        t0 = time.perf_counter()
        mono.update(f / fps, kp[f], wl[f])
        times.append(time.perf_counter() - t0)
    steady = np.array(times[WARMUP:])
    print(f"live, {name} ({len(kp)} instants): median {1000 * np.median(steady):.2f} ms, "
          f"p95 {1000 * np.percentile(steady, 95):.2f} ms, max {1000 * steady.max():.1f} ms "
          f"per instant (floor refits included), mean {1000 * steady.mean():.2f} ms")


def throughput(video: Path, room_frame: bool, height_m: float | None = None) -> float:
    """Steady-state frames per second of `Pipeline` on one video file."""
    done: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:
        pipe = Pipeline([str(video)], folder=Path(tmp) / "take",
                        settings=PipelineSettings(room_frame=room_frame, write_video=False,
                                                  subject_height_m=height_m),
                        listeners=[lambda _inst: done.append(time.perf_counter())])
        pipe.run()
    return (len(done) - 1 - WARMUP) / (done[-1] - done[WARMUP])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    if not OFFICE.is_file():
        print(f"{OFFICE} not found (../shared/data): office figures skipped")
    else:
        office = office_landmarks()
        offline("office clip", *office)
        live("office clip", *office)
        live("office clip, the person's height given", *office,
             LiveSettings(subject_height_m=HEIGHT_M))
    minute = synthetic_minute()
    offline("synthetic minute", *minute)
    live("synthetic minute", *minute)
    live("synthetic minute, the person's height given", *minute,
         LiveSettings(subject_height_m=HEIGHT_M))
    from capture.samples import demo_videos, fetch_demo

    videos = [("demo cam01 (1080x1920)", demo_videos(fetch_demo())[0])]
    if OFFICE.is_file():
        videos.append(("office clip (720x720)", OFFICE))
    for name, video in videos:
        variants = {"none": (False, None), "fit": (True, None), "height": (True, HEIGHT_M)}
        rates: dict[str, list[float]] = {k: [] for k in variants}
        for _ in range(args.rounds):
            for key, (room, height) in variants.items():
                rates[key].append(throughput(video, room, height))
        med = {k: statistics.median(v) for k, v in rates.items()}
        rounds = ", ".join(f"{a:.1f}/{b:.1f}/{c:.1f}" for a, b, c in
                           zip(rates["fit"], rates["height"], rates["none"], strict=True))
        print(f"iaso record, one camera, {name}: room frame (the fit) {med['fit']:.1f} "
              f"frames/s, with the person's height {med['height']:.1f}, hip-centred world "
              f"landmarks {med['none']:.1f} frames/s: {med['fit'] / med['none']:.2f}x and "
              f"{med['height'] / med['none']:.2f}x (rounds, fit/height/no fit: {rounds})")


if __name__ == "__main__":
    main()
