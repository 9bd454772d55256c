"""The joint angles of a recorded session: ``pose3d.csv`` in, ``angles.csv`` out.

The confidence of a landmark comes from the views that triangulated it (``{name}_ncams`` of
``pose3d.csv``) in a calibrated session, and from MediaPipe's visibility in camera 0
(``pose2d_cam0.csv``, matched by time) in a one-camera session.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from iaso import csvio
from iaso.errors import InputFileError
from iaso.session import pose2d_name, resolve_pose3d
from iaso.skeleton import N_LANDMARKS
from iaso.units import require_metres
from kinematics.angles import angle_confidence, joint_angles
from kinematics.confidence import views_confidence, visibility_confidence
from kinematics.table import ANGLES_FILE, AnglesTable, write_angles


def _visibility_at(folder: Path, time_s: np.ndarray) -> np.ndarray:
    """Camera 0's visibility (N, 33) at the instants ``time_s`` (nearest frame within half
    a frame period; 0 where there is none)."""
    path = folder / pose2d_name(0)
    out = np.zeros((time_s.size, N_LANDMARKS))
    if not path.is_file() or time_s.size == 0:
        return out
    table = csvio.read_pose2d(path)
    if len(table) == 0:
        return out
    t = table.time_s
    order = np.argsort(t)
    t, vis = t[order], table.keypoints[order, :, 2]
    hi = np.clip(np.searchsorted(t, time_s), 0, t.size - 1)
    lo = np.clip(hi - 1, 0, t.size - 1)
    j = np.where(np.abs(t[lo] - time_s) <= np.abs(t[hi] - time_s), lo, hi)
    half_period = 0.5 * float(np.median(np.diff(t))) if t.size > 1 else np.inf
    near = np.abs(t[j] - time_s) <= half_period + 1e-9
    out[near] = vis[j[near]]
    return out


def angles_of_table(pose: csvio.Pose3DTable, up_axis: str,
                    landmark_confidence: np.ndarray | None = None) -> AnglesTable:
    """Angles of a ``pose3d.csv`` table; the confidence from its views unless
    ``landmark_confidence`` (N, 33) is given."""
    conf = views_confidence(pose.ncams) if landmark_confidence is None else landmark_confidence
    return AnglesTable(pose.frame.copy(), pose.time_s.copy(), joint_angles(pose.points, up_axis),
                       angle_confidence(conf))


def session_angles(folder: str | os.PathLike[str]) -> AnglesTable:
    """The angles of a session folder's ``pose3d.csv`` (see the module docstring).

    Raises
    ------
    InputFileError
        When the folder is not a session or has no ``pose3d.csv``.
    """
    csv_path, info = resolve_pose3d(folder)
    if info is None:
        raise InputFileError(f"{folder}: not a session folder (no session.json beside "
                             f"{csv_path.name})")
    pose = csvio.read_pose3d(csv_path)
    require_metres(pose.points, str(csv_path))
    conf = None
    if info.mode == "single":
        conf = visibility_confidence(_visibility_at(csv_path.parent, pose.time_s))
    return angles_of_table(pose, info.up_axis, conf)


def write_session_angles(folder: str | os.PathLike[str]) -> tuple[Path, AnglesTable]:
    """Compute and write ``angles.csv`` into the session folder; (its path, the table)."""
    table = session_angles(folder)
    path = Path(folder) / ANGLES_FILE
    write_angles(path, table)
    return path, table
