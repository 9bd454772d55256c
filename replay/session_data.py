"""Everything the replay shows, loaded from a session folder (or a bare ``pose3d.csv``).

A missing or unreadable video or 2D table is not fatal: the camera is listed with the
problem (shown in the status bar) and the rest replays. A folder that is not a session or a
``pose3d.csv`` that cannot be read raises `InputFileError` naming the file.
"""

from __future__ import annotations

import csv
import logging
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from iaso import csvio
from iaso.errors import InputFileError
from iaso.session import SessionInfo, pose2d_name, resolve_pose3d, video_name
from iaso.units import require_metres
from kinematics.angles import joint_angles
from replay.timeline import clean_times, map_frames
from replay.view3d import to_z_up

log = logging.getLogger(__name__)
PHASES_FILE = "tug_phases.csv"
FloatArray = npt.NDArray[np.float64]


@dataclass
class CameraTrack:
    """One camera of the session as the replay uses it.

    ``frame_map`` (N,) gives for every 3D frame the video frame (-1: none close in time);
    ``keypoints`` (M, 33, 3) are the 2D landmarks per video frame (px, px, visibility).
    """

    index: int
    name: str
    video_path: Path | None
    size: tuple[int, int]
    keypoints: FloatArray | None
    frame_map: npt.NDArray[np.int64]
    problem: str | None = None


@dataclass
class ReplayData:
    """A session ready to replay; ``points`` (N, 33, 3) are Z-up metres, ``angles`` their
    joint angles."""

    source: Path
    info: SessionInfo | None
    up_axis: str
    frame: npt.NDArray[np.int64]
    time_s: FloatArray
    points: FloatArray
    posture: list[str] | None
    cameras: list[CameraTrack]
    phases: list[str] | None = None
    problems: list[str] = field(default_factory=list)
    #: (N, K) joint angles of ``points`` (`kinematics.angles`), degrees.
    angles: FloatArray | None = None

    def __len__(self) -> int:
        return int(self.time_s.size)


def _fps(info: SessionInfo | None, time_s: FloatArray) -> float:
    dt = np.diff(time_s[np.isfinite(time_s)])
    dt = dt[dt > 0]
    if dt.size:
        return float(1.0 / np.median(dt))
    return float(info.sources[0].fps) if info and info.sources else 30.0


def _camera(folder: Path, cam: int, info: SessionInfo, times: FloatArray,
            fps: float) -> CameraTrack:
    src = info.sources[cam]
    video = folder / video_name(cam)
    table_path = folder / pose2d_name(cam)
    problem = None
    keypoints, vtimes = None, np.zeros(0)
    try:
        t2 = csvio.read_pose2d(table_path)
        keypoints, vtimes = _per_video_frame(t2, src.fps or fps)
    except InputFileError as err:
        problem = str(err)
    if not video.is_file():
        problem = f"{video}: video missing" + (f"; {problem}" if problem else "")
        video = None
    elif keypoints is None:
        # Without the 2D table the video rows are still the frames at 1/fps.
        vtimes = times[0] + np.arange(max(1, src.frames or len(times))) / (src.fps or fps)
    tolerance = 0.75 / (src.fps or fps)
    fmap = map_frames(times, vtimes, tolerance) if vtimes.size else np.full(len(times), -1)
    return CameraTrack(cam, src.name, video, (src.width, src.height), keypoints, fmap, problem)


def _per_video_frame(t2: csvio.Pose2DTable, fps: float) -> tuple[FloatArray, FloatArray]:
    """2D landmarks (M, 33, 3) and times (M,) of the video's frames 0..M-1 from a pose2d
    table whose ``frame`` column names them. Usually one row per frame; a video copied from
    a file paced ``--realtime`` also holds the frames that were dropped before estimation:
    they get NaN landmarks and times interpolated between their neighbours'."""
    frames = t2.frame
    if frames.size == 0 or np.array_equal(frames, np.arange(frames.size)) or \
            frames.min() < 0 or np.any(np.diff(frames) <= 0):
        return t2.keypoints, clean_times(t2.time_s, fps)
    known = clean_times(t2.time_s, fps)
    n = int(frames[-1]) + 1
    keypoints = np.full((n, *t2.keypoints.shape[1:]), np.nan)
    keypoints[frames] = t2.keypoints
    every = np.arange(n)
    times = np.interp(every, frames, known)
    before = every < frames[0]  # dropped before the first estimated frame: at 1/fps
    times[before] = known[0] - (frames[0] - every[before]) / fps
    return keypoints, times


def read_phases(path: Path, frame: npt.NDArray[np.int64]) -> list[str]:
    """Phase per 3D frame from a ``tug_phases.csv`` (``frame,time_s,phase``); "" where the
    file has no row for a frame."""
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError) as err:
        raise InputFileError(f"{path}: cannot read ({err})") from err
    if not rows or rows[0][:1] != ["frame"] or "phase" not in rows[0]:
        raise InputFileError(f"{path}: expected a header frame,time_s,phase")
    j = rows[0].index("phase")
    by_frame: dict[int, str] = {}
    for n, row in enumerate(rows[1:], start=2):
        if len(row) <= j:
            continue  # a last line cut short
        try:
            by_frame[int(row[0])] = row[j].strip()
        except ValueError as err:
            raise InputFileError(f"{path}: row {n}, column frame: expected a whole number, "
                                 f"got {row[0]!r}") from err
    return [by_frame.get(int(f), "") for f in frame]


def load_session(path: str | os.PathLike[str], *, phases: Path | None = None,
                 up_axis: str | None = None) -> ReplayData:
    """Load a session folder or ``pose3d.csv`` for replay (see module docstring).

    ``up_axis`` overrides the session's (a bare CSV without ``session.json`` defaults to
    ``"+z"``).
    """
    csv_path, info = resolve_pose3d(path)
    table = csvio.read_pose3d(csv_path)
    if len(table) == 0:
        raise InputFileError(f"{csv_path}: no frames to replay")
    require_metres(table.points, str(csv_path))
    up = up_axis or (info.up_axis if info else "+z")
    fps = _fps(info, table.time_s)
    times = clean_times(table.time_s, fps)
    folder = csv_path.parent
    cams = [_camera(folder, c, info, times, fps) for c in range(len(info.sources))] if info \
        else []
    posture = table.extra.get("posture")
    data = ReplayData(csv_path.parent if info else csv_path, info, up, table.frame, times,
                      to_z_up(table.points, up), posture, cams)
    data.problems = [c.problem for c in cams if c.problem]
    data.angles = joint_angles(data.points, "+z")  # points are Z-up here
    phase_file = phases or folder / PHASES_FILE
    if phase_file.is_file():
        try:
            data.phases = read_phases(phase_file, table.frame)
        except InputFileError as err:
            data.problems.append(str(err))
    elif phases is not None:
        raise InputFileError(f"{phases}: no such TUG phases file")
    for p in data.problems:
        log.warning("%s", p)
    return data
