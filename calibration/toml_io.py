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

from calibration import validation
from iaso.errors import CalibrationError, RecordingError
from iaso.privacy import make_output_dir, output_file
from iaso.rig import Camera, Rig
from iaso.session import UP_AXES

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10 on the Jetson
    import tomli as tomllib

def _numbers(where: str, value: Any, want: tuple[int, ...] | None = None) -> np.ndarray:
    """``value`` as a float array (of shape ``want``), finite; `CalibrationError` naming
    ``where`` for text, ragged lists, a wrong shape, NaN or infinity."""
    if isinstance(value, (str, bool, dict)):
        raise CalibrationError(f"{where} must be numbers, got {value!r}")
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as err:
        raise CalibrationError(f"{where} must be numbers, got {value!r}") from err
    if want is not None and arr.shape != want:
        shape = "x".join(str(s) for s in arr.shape) or "a scalar"
        raise CalibrationError(f"{where} must be {'x'.join(map(str, want))}, got {shape}")
    if not np.isfinite(arr).all():
        raise CalibrationError(f"{where} contains NaN or infinity")
    return arr


def camera_from_dict(data: dict[str, Any], where: str) -> Camera:
    """Build a `Camera` from one ``[cam_N]`` table; ``where`` prefixes every message, and
    every value is checked (`calibration.validation`)."""
    for key in ("size", "matrix"):
        if key not in data:
            raise CalibrationError(f"{where}.{key} is missing")
    size = validation.check_size(_numbers(f"{where}.size", data["size"], (2,)), f"{where}.size")
    K = _numbers(f"{where}.matrix", data["matrix"], (3, 3))
    validation.check_matrix(K, size, f"{where}.matrix")
    dist = _numbers(f"{where}.distortions", data.get("distortions", [0.0] * 5)).reshape(-1)
    validation.check_distortions(dist, f"{where}.distortions")
    rot = _numbers(f"{where}.rotation", data.get("rotation", [0.0, 0.0, 0.0]))
    if rot.shape not in ((3,), (3, 3)):  # some tools write the matrix, not the vector
        raise CalibrationError(f"{where}.rotation must be 3 (a rotation vector) or 3x3 (a "
                               f"rotation matrix), got {'x'.join(map(str, rot.shape))}")
    rot = validation.rotation_vector(rot, f"{where}.rotation")
    trans = _numbers(f"{where}.translation", data.get("translation", [0.0, 0.0, 0.0]), (3,))
    validation.check_translation(trans, f"{where}.translation")
    fisheye = data.get("fisheye", False)
    if not isinstance(fisheye, bool):
        raise CalibrationError(f"{where}.fisheye must be true or false, got {fisheye!r}")
    if fisheye:
        raise CalibrationError(f"{where}.fisheye = true: fisheye lenses are not supported "
                               "(calibrate with OpenCV's pinhole model and distortions)")
    name = validation.check_name(data.get("name", where.split("[")[-1].rstrip("]")),
                                 f"{where}.name")
    return Camera(name, size, K, dist, rot, trans)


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
    validation.check_unique_names([c.name for c in cams], keys, where)
    meta = data.get("metadata", {})
    if not isinstance(meta, dict):
        raise CalibrationError(f"{where}: metadata must be a [metadata] table, got {meta!r}")
    meta = dict(meta)
    up = meta.pop("up_axis", "+z")
    if up not in UP_AXES:
        raise CalibrationError(
            f"{where}: [metadata].up_axis must be one of {', '.join(UP_AXES)}, got {up!r}"
        )
    world = meta.pop("world_frame", "unspecified")
    if not isinstance(world, str):
        raise CalibrationError(f"{where}: [metadata].world_frame must be text, got {world!r}")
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
    make_output_dir(path.parent)
    try:
        with output_file(path) as tmp:
            tmp.write_text(tomli_w.dumps(rig_to_dict(rig)), encoding="utf-8")
    except OSError as err:
        raise RecordingError(f"{path}: cannot write calibration ({err.strerror})") from err
    return path
