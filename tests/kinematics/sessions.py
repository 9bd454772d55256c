"""A session folder on disk from known poses (for ``iaso angles`` and the exports)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from iaso import csvio
from iaso.session import SessionInfo, SourceInfo, write_session_info
from tests.kinematics.skeletons import POSES_FOR_SESSIONS, build

FPS = 60.0


def poses(n: int) -> np.ndarray:
    """(n, 33, 3) frames cycling through a few known poses, shifted a little each frame."""
    base = [build(p) for p in POSES_FOR_SESSIONS]
    drift = np.arange(n)[:, None, None] * np.array([0.01, 0.0, 0.0])
    return np.stack([base[i % len(base)] for i in range(n)]) + drift


def write_session(folder: Path, points: np.ndarray, *, mode: str = "multi",
                  up_axis: str = "+z", ncams: np.ndarray | None = None,
                  fps: float = FPS, first_frame: int = 0) -> Path:
    """A session with ``pose3d.csv`` = ``points`` (N, 33, 3) and a ``session.json``; two
    video sources (none for ``mode="single"``: one)."""
    n = len(points)
    table = csvio.Pose3DTable.empty_like(n)
    table.frame = np.arange(n) + first_frame
    table.time_s = np.arange(n) / fps + 2.0
    table.points = points
    table.ncams = (np.where(np.isfinite(points).all(axis=-1), 2, 0) if ncams is None
                   else ncams).astype(np.int64)
    folder.mkdir(parents=True, exist_ok=True)
    csvio.write_pose3d(folder / "pose3d.csv", table)
    cams = 1 if mode == "single" else 2
    sources = [SourceInfo(index=i, name=f"cam{i:02d}", kind="video", spec=f"v{i}.mp4", fps=fps,
                          width=640, height=480, frames=n) for i in range(cams)]
    write_session_info(folder, SessionInfo(
        sources=sources, mode=mode, world_frame="floor" if mode == "multi" else "hips",
        up_axis=up_axis, start_unix=1.7e9, start_iso="2026-01-01T00:00:00Z", frames_3d=n,
        duration_s=n / fps, status="complete"))
    return folder
