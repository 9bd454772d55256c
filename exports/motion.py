"""A session's 3D landmarks as a motion to export, and the axis conventions of the tools.

OpenSim (TRC, .mot) expects Y up; C3D tools (Mokka, Visual3D, Vicon) Z up. `to_axes` turns
the session's frame, whose up axis ``session.json`` states, into either by a rotation (never
a mirror), so the subject's left stays left.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from iaso import csvio
from iaso.errors import InputFileError, UsageError
from iaso.session import POSE3D_FILE, UP_AXES, SessionInfo, read_session_info
from iaso.units import require_metres

FloatArray = npt.NDArray[np.float64]
TARGET_AXES = ("y", "z", "session")
#: Length units of the exports and their factor from metres.
UNIT_SCALE = {"m": 1.0, "mm": 1000.0}


@dataclass(frozen=True)
class Motion:
    """Landmark trajectories of a session.

    Attributes
    ----------
    folder : Path
    points_m : ndarray of shape (N, 33, 3)
        Metres, in the session's world frame; NaN where missing.
    time_s : ndarray of shape (N,)
        Session time of each frame.
    rate_hz : float
        Frame rate (from the median frame interval).
    info : SessionInfo
    """

    folder: Path
    points_m: FloatArray
    time_s: FloatArray
    rate_hz: float
    info: SessionInfo


def frame_rate_hz(time_s: FloatArray, fallback_hz: float) -> float:
    """Rate from the median interval of ``time_s`` (N,); ``fallback_hz`` for < 2 frames."""
    dt = np.diff(time_s[np.isfinite(time_s)])
    dt = dt[dt > 0]
    return float(1.0 / np.median(dt)) if dt.size else float(fallback_hz)


def load_motion(folder: str | os.PathLike[str]) -> Motion:
    """The 3D landmarks of a session folder.

    Raises
    ------
    InputFileError
        When the folder is not a session, or it holds no 3D landmarks (no ``pose3d.csv``,
        no rows, or not one landmark in any row).
    """
    folder = Path(folder)
    info = read_session_info(folder)
    path = folder / POSE3D_FILE
    if not path.is_file():
        raise InputFileError(f"{folder}: no 3D landmarks to export (no {POSE3D_FILE})")
    table = csvio.read_pose3d(path)
    if len(table) == 0 or not np.isfinite(table.points).any():
        raise InputFileError(f"{path}: no 3D landmarks to export ({len(table)} rows, none "
                             "with a landmark)")
    require_metres(table.points, str(path))
    fallback = info.sources[0].fps if info.sources else 30.0
    return Motion(folder, table.points, table.time_s, frame_rate_hz(table.time_s, fallback),
                  info)


def axes_rotation(up_axis: str, target: str) -> FloatArray:
    """Rotation (3, 3) taking the session frame with up axis ``up_axis`` to the ``target``
    convention: ``"y"`` (up is +Y, OpenSim), ``"z"`` (up is +Z, C3D tools) or
    ``"session"`` (unchanged). Row i is new axis i in session coordinates.

    For ``"y"`` the session's axes are permuted cyclically (a +z-up frame's x, y, z become
    Z, X, Y, as Pose2Sim writes them), with signs that keep it a rotation.
    """
    if up_axis not in UP_AXES:
        raise UsageError(f"up axis must be one of {', '.join(UP_AXES)}, got {up_axis!r}")
    if target not in TARGET_AXES:
        raise UsageError(f"axes must be one of {', '.join(TARGET_AXES)}, got {target!r}")
    if target == "session":
        return np.eye(3)
    k, sign = "xyz".index(up_axis[1]), 1.0 if up_axis[0] == "+" else -1.0
    e = np.eye(3)
    up = sign * e[k]
    first = e[(k + 2) % 3]  # the session axis that becomes the new X
    if target == "y":
        x, y = first, up
        return np.stack([x, y, np.cross(x, y)])
    x, z = e[(k + 1) % 3], up  # Z up: the next cyclic axis is the new X
    return np.stack([x, np.cross(z, x), z])


def to_axes(points: npt.ArrayLike, up_axis: str, target: str) -> FloatArray:
    """Points (..., 3) of a frame with ``up_axis``, in the ``target`` convention
    (`axes_rotation`)."""
    return np.asarray(points, dtype=np.float64) @ axes_rotation(up_axis, target).T


def marker_labels(prefix: str = "") -> list[str]:
    """The 33 landmark names as marker labels, each after ``prefix`` (e.g. ``"P01:"``, the
    Vicon habit of naming the subject).

    Raises
    ------
    UsageError
        When ``prefix`` is not printable ASCII without spaces or tabs (the TRC columns are
        tab-separated and C3D labels are conventionally ASCII).
    """
    if not (prefix.isascii() and prefix.isprintable()) or any(c.isspace() for c in prefix):
        raise UsageError(f"--prefix must be printable ASCII without spaces, got {prefix!r}")
    from iaso.skeleton import LANDMARK_NAMES

    return [prefix + name for name in LANDMARK_NAMES]
