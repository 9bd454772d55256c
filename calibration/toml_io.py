"""The canonical calibration file: aniposelib's TOML schema (read by Anipose, Pose2Sim and
FreeMoCap too).

::

    [cam_0]
    name = "cam01"
    size = [1088, 1920]            # width, height in pixels
    matrix = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]
    distortions = [k1, k2, p1, p2, k3]
    rotation = [rx, ry, rz]        # Rodrigues, world -> camera
    translation = [tx, ty, tz]     # metres, world -> camera

    [metadata]
    world_frame = "qualisys"
    up_axis = "+z"
    units = "m"
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w
from scipy.spatial.transform import Rotation

from iaso.errors import CalibrationError, RecordingError
from iaso.rig import Camera, Rig
from iaso.session import UP_AXES

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10 on the Jetson
    import tomli as tomllib

_DIST_LENGTHS = (4, 5, 8, 12, 14)


def _matrix(where: str, value: Any, rows: int, cols: int) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise CalibrationError(f"{where} must be numbers, got {value!r}") from err
    want = (rows,) if cols == 0 else (rows, cols)
    if arr.shape != want:
        shape = "x".join(str(s) for s in arr.shape) or "a scalar"
        raise CalibrationError(f"{where} must be {'x'.join(map(str, want))}, got {shape}")
    if not np.isfinite(arr).all():
        raise CalibrationError(f"{where} contains NaN or infinity")
    return arr


def camera_from_dict(data: dict[str, Any], where: str) -> Camera:
    """Build a `Camera` from one ``[cam_N]`` table; ``where`` prefixes every message."""
    for key in ("size", "matrix"):
        if key not in data:
            raise CalibrationError(f"{where}.{key} is missing")
    size = _matrix(f"{where}.size", data["size"], 2, 0)
    if (size <= 0).any() or (size != np.round(size)).any():
        raise CalibrationError(f"{where}.size must be two positive integers [width, height]")
    K = _matrix(f"{where}.matrix", data["matrix"], 3, 3)
    if K[0, 0] <= 0 or K[1, 1] <= 0:
        raise CalibrationError(f"{where}.matrix must have positive focal lengths")
    dist = np.asarray(data.get("distortions", [0.0] * 5), dtype=np.float64).reshape(-1)
    if dist.size not in _DIST_LENGTHS:
        raise CalibrationError(
            f"{where}.distortions must have 4, 5, 8, 12 or 14 values, got {dist.size}"
        )
    rot = np.asarray(data.get("rotation", [0.0, 0.0, 0.0]), dtype=np.float64)
    if rot.shape == (3, 3):  # some tools write the matrix instead of the Rodrigues vector
        rot = Rotation.from_matrix(rot).as_rotvec()
    rot = _matrix(f"{where}.rotation", rot, 3, 0)
    trans = _matrix(f"{where}.translation", data.get("translation", [0.0, 0.0, 0.0]), 3, 0)
    name = str(data.get("name", where.split("[")[-1].rstrip("]")))
    return Camera(name, (int(size[0]), int(size[1])), K, dist, rot, trans)


def rig_from_dict(data: dict[str, Any], where: str) -> Rig:
    """Build a `Rig` from a parsed TOML document."""
    keys = sorted((k for k in data if k.startswith("cam_")), key=_cam_order)
    if not keys:
        raise CalibrationError(f"{where}: no [cam_N] tables found")
    cams = []
    for k in keys:
        if not isinstance(data[k], dict):
            raise CalibrationError(f"{where}: [{k}] must be a table")
        cams.append(camera_from_dict(data[k], f"{where}: [{k}]"))
    meta = dict(data.get("metadata", {}))
    up = str(meta.pop("up_axis", "+z"))
    if up not in UP_AXES:
        raise CalibrationError(
            f"{where}: [metadata].up_axis must be one of {', '.join(UP_AXES)}, got {up!r}"
        )
    world = str(meta.pop("world_frame", "unspecified"))
    return Rig(cams, world_frame=world, up_axis=up, metadata=meta)


def _cam_order(key: str) -> tuple[int, str]:
    tail = key[4:]
    return (int(tail), "") if tail.isdigit() else (math.inf, tail)  # type: ignore[return-value]


def read_toml(path: str | os.PathLike[str]) -> dict[str, Any]:
    """A calibration file's TOML document; `CalibrationError` naming the file when it is
    missing, unreadable or not TOML."""
    path = Path(path)
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError as err:
        raise CalibrationError(f"{path}: calibration file not found") from err
    except (OSError, UnicodeDecodeError) as err:
        raise CalibrationError(f"{path}: cannot read ({err})") from err
    except tomllib.TOMLDecodeError as err:
        raise CalibrationError(f"{path}: not valid TOML ({err})") from err


def load_rig(path: str | os.PathLike[str]) -> Rig:
    """Read a calibration TOML; `CalibrationError` names the file and field on any problem."""
    return rig_from_dict(read_toml(path), str(path))


def rig_to_dict(rig: Rig) -> dict[str, Any]:
    """The TOML document of a rig, as plain Python values."""
    doc: dict[str, Any] = {}
    for i, c in enumerate(rig.cameras):
        doc[f"cam_{i}"] = {
            "name": c.name,
            "size": [int(c.size[0]), int(c.size[1])],
            "matrix": c.matrix.tolist(),
            "distortions": c.distortions.tolist(),
            "rotation": c.rotation.tolist(),
            "translation": c.translation.tolist(),
            "fisheye": False,
        }
    meta = {k: v for k, v in rig.metadata.items() if isinstance(v, (str, int, float, bool))}
    meta.update({"world_frame": rig.world_frame, "up_axis": rig.up_axis, "units": "m"})
    doc["metadata"] = meta
    return doc


def save_rig(rig: Rig, path: str | os.PathLike[str]) -> Path:
    """Write a rig as TOML (temporary file + rename). Returns the path written."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(tomli_w.dumps(rig_to_dict(rig)), encoding="utf-8")
        os.replace(tmp, path)
    except OSError as err:
        raise RecordingError(f"{path}: cannot write calibration ({err.strerror})") from err
    return path
