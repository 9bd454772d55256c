"""Triangulation speed: batched DLT vs the per-point loop, the per-frame cost of the
robust triangulation (live use) for 2 and 4 cameras, and of the offline processing with
and without the spatio-temporal refinement on takes of growing length (should scale
linearly).

Run: ``.venv/bin/python benchmarks/bench_triangulation.py [--frames 10000]``
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from iaso.dlt import triangulate
from iaso.rig import Camera, Rig
from iaso.skeleton import MIRROR_PERMUTATION, N_LANDMARKS
from tests.iaso.dlt_loop import triangulate_loop
from triangulation.live import LiveTriangulator
from triangulation.offline import OfflineSettings, process_offline
from triangulation.robust import triangulate_robust


def ring(n: int) -> Rig:
    """``n`` 1088x1920 portrait cameras 3.5 m around the origin, looking at (0, 0, 1)."""
    cams = []
    for i in range(n):
        a = 2 * np.pi * i / n + 0.4
        pos = np.array([3.5 * np.cos(a), 3.5 * np.sin(a), 1.6])
        z = np.array([0.0, 0.0, 1.0]) - pos
        z /= np.linalg.norm(z)
        x = np.cross(z, (0.0, 0.0, 1.0))
        x /= np.linalg.norm(x)
        R = np.stack([x, np.cross(z, x), z])
        K = np.array([[1600.0, 0, 544], [0, 1600.0, 960], [0, 0, 1]])
        cams.append(Camera(f"cam{i + 1:02d}", (1088, 1920), K, np.array([-0.05, 0.01, 0, 0, 0]),
                           cv2.Rodrigues(R)[0].ravel(), -R @ pos))
    return Rig(cams, world_frame="benchmark")


def scene(rig: Rig, frames: int, seed: int = 0):
    """Noisy keypoints (C, F, 33, 3) with outliers and a swapped camera, and world landmarks."""
    rng = np.random.default_rng(seed)
    body = rng.uniform(-0.25, 0.25, (N_LANDMARKS, 3)) * (1, 1, 3) + (0, 0, 1)
    pts = body + rng.normal(0, 0.02, (frames, N_LANDMARKS, 3)).cumsum(axis=0) * 0.05
    kp = np.concatenate([rig.project(pts) + rng.normal(0, 2.0, (len(rig), frames, N_LANDMARKS, 2)),
                         rng.uniform(0.6, 1.0, (len(rig), frames, N_LANDMARKS, 1))], axis=-1)
    out = rng.random(kp.shape[:3]) < 0.05
    kp[..., :2][out] += rng.normal(0, 80, (out.sum(), 2))
    swap = rng.random(frames) < 0.05
    kp[0, swap] = kp[0, swap][:, list(MIRROR_PERMUTATION)]
    hips = pts[:, 23:25].mean(axis=1, keepdims=True)
    world = np.stack([(pts - hips) @ c.rotation_matrix.T for c in rig.cameras])
    return pts, kp, world


def bench_dlt(frames: int) -> None:
    rig = ring(4)
    _, kp, _ = scene(rig, frames)
    P = rig.projections()
    x = rig.undistort(kp[..., :2])
    w = kp[..., 2]
    t0 = time.perf_counter()
    looped = triangulate_loop(P, x, w)
    t_loop = time.perf_counter() - t0
    print(f"DLT of {frames} frames x {N_LANDMARKS} landmarks, 4 cameras "
          f"(5 % outlier views, visibility weights):")
    print(f"  per-point loop  tests.iaso.dlt_loop.triangulate_loop   {t_loop:8.3f} s")
    for method in ("svd", "adjugate", "auto"):
        name = f"iaso.dlt.triangulate(method={method!r})"
        best = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            batched = triangulate(P, x, w, method=method)
            best = min(best, time.perf_counter() - t0)
        diff = float(np.nanmax(np.abs(batched - looped)))
        same_nan = bool((np.isnan(batched) == np.isnan(looped)).all())
        print(f"  batched {name:40s} {best:8.3f} s  -> {t_loop / best:6.1f}x faster; "
              f"max |difference| {diff:.1e} m; same missing points: {same_nan}")


def bench_robust(n_cameras: int, frames: int = 300) -> None:
    rig = ring(n_cameras)
    _, kp, world = scene(rig, frames, seed=1)
    triangulate_robust(rig, kp[:, :1], world[:, :1])  # warm-up
    t0 = time.perf_counter()
    for f in range(frames):
        triangulate_robust(rig, kp[:, f:f + 1], world[:, f:f + 1])
    per_frame = (time.perf_counter() - t0) / frames
    live = LiveTriangulator(rig)
    t0 = time.perf_counter()
    for f in range(frames):
        live.update(f / 60, kp[:, f], world[:, f])
    per_live = (time.perf_counter() - t0) / frames
    t0 = time.perf_counter()
    triangulate_robust(rig, kp, world)
    whole = time.perf_counter() - t0
    print(f"robust triangulation, {n_cameras} cameras: {1000 * per_frame:.2f} ms per frame (F=1), "
          f"{1000 * per_live:.2f} ms with One-Euro (LiveTriangulator), "
          f"{1000 * whole / frames:.3f} ms per frame batched over {frames} frames")


def bench_offline(frames_list=(300, 1200)) -> None:
    rig = ring(4)
    for frames in frames_list:
        _, kp, world = scene(rig, frames, seed=2)
        times = {}
        for name, settings in (("without refinement", OfflineSettings(refine=None)),
                               ("refined", OfflineSettings())):
            t0 = time.perf_counter()
            process_offline(rig, kp, world, 60.0, settings)
            times[name] = time.perf_counter() - t0
        print(f"process_offline, 4 cameras, {frames} frames: " + ", ".join(
            f"{name} {1000 * t / frames:.2f} ms per frame" for name, t in times.items()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=10_000)
    args = parser.parse_args()
    bench_dlt(args.frames)
    for n in (2, 4):
        bench_robust(n)
    bench_offline()


if __name__ == "__main__":
    main()
