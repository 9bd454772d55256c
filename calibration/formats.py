"""Other tools' calibration files: OpenCV YAML (read and write), caliscope, TemugeB.

OpenCV YAML (``cv::FileStorage``)
    Written as ``camera_count`` plus one map per camera ``cam_N`` with ``name``,
    ``image_width``, ``image_height``, ``camera_matrix``, ``distortion_coefficients``, ``R``
    (3x3, world -> camera) and ``T`` (3x1, metres), and ``world_frame`` / ``up_axis``. Read:
    that layout, OpenCV's ``calibration.cpp`` output (top-level ``camera_matrix``,
    ``distortion_coefficients``, ``image_width``, ``image_height``) and ``stereo_calib.cpp``'s
    ``M1 D1 M2 D2`` (+ ``R T``, camera 1 <- camera 0, in board units: give ``unit_m``).
caliscope ``camera_array.toml``
    ``[cameras.N]``: ``size``, ``matrix``, ``distortions``, ``rotation`` as a 3x3 matrix and
    ``translation`` in metres, world -> camera (checked: the camera centres ``-R^T t`` of
    the charuco_4cam sample match this project's own calibration of its videos to ~1.5 cm).
TemugeB python_stereo_camera_calibrate (``cameraN_intrinsics.dat``, ``cameraN_rot_trans.dat``)
    ``intrinsic:`` 3x3, ``distortion:`` 5; ``R:`` 3x3, ``T:`` 3, world (camera 0) -> camera,
    T in the unit of ``checkerboard_box_size_scale`` in ``calibration_settings.yaml`` (its
    README uses cm): the caller gives metres per unit. Image size from that YAML when found.
"""

from __future__ import annotations

import logging
import os
import re
import sys
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from calibration.importers import _block, _read_blocks, estimate_up_axis
from calibration.toml_io import camera_from_dict
from iaso.errors import CalibrationError, RecordingError
from iaso.rig import Camera, Rig

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

log = logging.getLogger(__name__)


def save_opencv_yaml(rig: Rig, path: str | os.PathLike[str]) -> Path:
    """Write ``rig`` with ``cv::FileStorage`` (YAML, or XML if the name ends in .xml)."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise RecordingError(f"{path}: cannot create folder ({err.strerror})") from err
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    if not fs.isOpened():
        raise RecordingError(f"{path}: cannot write OpenCV calibration file")
    fs.write("camera_count", len(rig))
    fs.write("world_frame", rig.world_frame)
    fs.write("up_axis", rig.up_axis)
    fs.write("units", "m")
    for i, c in enumerate(rig.cameras):
        fs.startWriteStruct(f"cam_{i}", cv2.FileNode_MAP)
        fs.write("name", c.name)
        fs.write("image_width", int(c.size[0]))
        fs.write("image_height", int(c.size[1]))
        fs.write("camera_matrix", c.matrix)
        fs.write("distortion_coefficients", c.distortions.reshape(1, -1))
        fs.write("R", c.rotation_matrix)
        fs.write("T", c.translation.reshape(3, 1))
        fs.endWriteStruct()
    fs.release()
    return path


def _mat(node: Any, where: str) -> np.ndarray:
    if node.empty():
        raise CalibrationError(f"{where} is missing")
    m = node.mat()
    if m is None:
        raise CalibrationError(f"{where} is not an !!opencv-matrix")
    return np.asarray(m, dtype=np.float64)


def _opencv_camera(node: Any, where: str, name: str) -> Camera:
    w, h = node.getNode("image_width"), node.getNode("image_height")
    if w.empty() or h.empty():
        raise CalibrationError(f"{where}: image_width / image_height are missing")
    data: dict[str, Any] = {
        "name": node.getNode("name").string() or name,
        "size": [int(w.real()), int(h.real())],
        "matrix": _mat(node.getNode("camera_matrix"), f"{where}.camera_matrix"),
        "distortions": _mat(node.getNode("distortion_coefficients"),
                            f"{where}.distortion_coefficients").ravel(),
    }
    if not node.getNode("R").empty():
        data["rotation"] = _mat(node.getNode("R"), f"{where}.R")
        data["translation"] = _mat(node.getNode("T"), f"{where}.T").ravel()
    return camera_from_dict(data, where)


def load_opencv_yaml(path: str | os.PathLike[str], *, unit_m: float | None = None,
                     size: tuple[int, int] | None = None) -> Rig:
    """Read an OpenCV FileStorage calibration (the layouts in the module docstring)."""
    path = Path(path)
    if not path.is_file():
        raise CalibrationError(f"{path}: calibration file not found")
    try:
        fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    except cv2.error as err:
        raise CalibrationError(f"{path}: not an OpenCV YAML/XML file ({err.err})") from err
    try:
        if not fs.getNode("camera_count").empty():
            n = int(fs.getNode("camera_count").real())
            cams = [_opencv_camera(fs.getNode(f"cam_{i}"), f"{path}: cam_{i}", f"cam_{i}")
                    for i in range(n)]
            world = fs.getNode("world_frame").string() or "unspecified"
            up = fs.getNode("up_axis").string() or estimate_up_axis(cams)
            return Rig(cams, world_frame=world, up_axis=up,
                       metadata={"source": f"opencv:{path.name}"})
        if not fs.getNode("camera_matrix").empty():
            cam = _opencv_camera(fs.root(), str(path), path.stem)
            return Rig([cam], world_frame=f"camera {cam.name}", up_axis="-y",
                       metadata={"source": f"opencv:{path.name}"})
        if not fs.getNode("M1").empty():
            return _stereo_calib(fs, path, unit_m, size)
    finally:
        fs.release()
    raise CalibrationError(f"{path}: no camera_count, camera_matrix or M1 entry: not an "
                           f"OpenCV calibration this reader knows")


def _stereo_calib(fs: Any, path: Path, unit_m: float | None,
                  size: tuple[int, int] | None) -> Rig:
    if size is None:
        raise CalibrationError(f"{path}: stereo_calib files do not record the image size; "
                               f"give it (--size WxH)")
    extr = fs
    if fs.getNode("R").empty():
        other = path.with_name(path.name.replace("intrinsics", "extrinsics"))
        if other == path or not other.is_file():
            raise CalibrationError(f"{path}: no R/T here and no {other.name} beside it")
        extr = cv2.FileStorage(str(other), cv2.FILE_STORAGE_READ)
    if unit_m is None:
        raise CalibrationError(f"{path}: T is in board-square units; give metres per unit "
                               f"(--unit-m)")
    R = _mat(extr.getNode("R"), f"{path}: R")
    T = _mat(extr.getNode("T"), f"{path}: T").ravel() * unit_m
    cams = [Camera("cam_0", size, _mat(fs.getNode("M1"), f"{path}: M1"),
                   _mat(fs.getNode("D1"), f"{path}: D1").ravel()),
            Camera("cam_1", size, _mat(fs.getNode("M2"), f"{path}: M2"),
                   _mat(fs.getNode("D2"), f"{path}: D2").ravel(), cv2.Rodrigues(R)[0].ravel(), T)]
    return Rig(cams, world_frame="camera cam_0", up_axis="-y",
               metadata={"source": f"opencv-stereo_calib:{path.name}"})


def import_caliscope(path: str | os.PathLike[str]) -> Rig:
    """Read caliscope's ``camera_array.toml`` (cameras marked ``ignore`` are skipped)."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError as err:
        raise CalibrationError(f"{path}: calibration file not found") from err
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
        raise CalibrationError(f"{path}: not a caliscope camera_array.toml ({err})") from err
    table = data.get("cameras")
    if not isinstance(table, dict) or not table:
        raise CalibrationError(f"{path}: no [cameras.N] tables (not a caliscope camera_array)")
    cams = []
    for key in sorted(table, key=lambda k: int(k) if str(k).isdigit() else 10**9):
        entry = dict(table[key])
        where = f"{path}: [cameras.{key}]"
        if entry.get("ignore", False):
            log.info("%s is marked ignore; skipped", where)
            continue
        if "rotation" not in entry or "translation" not in entry:
            raise CalibrationError(f"{where} has no rotation/translation: run caliscope's "
                                   f"extrinsic calibration first")
        entry["name"] = f"cam_{entry.get('cam_id', key)}"
        cams.append(camera_from_dict(entry, where))
    if not cams:
        raise CalibrationError(f"{path}: every camera is marked ignore")
    return Rig(cams, world_frame="caliscope world", up_axis=estimate_up_axis(cams),
               metadata={"source": f"caliscope:{path.name}"})


def _settings_size(folder: Path) -> tuple[int, int] | None:
    """frame_width / frame_height from a calibration_settings.yaml in or above ``folder``."""
    for cand in (folder / "calibration_settings.yaml", folder.parent / "calibration_settings.yaml"):
        if cand.is_file():
            text = cand.read_text(encoding="utf-8", errors="replace")
            w = re.search(r"^frame_width\s*:\s*(\d+)", text, re.M)
            h = re.search(r"^frame_height\s*:\s*(\d+)", text, re.M)
            if w and h:
                return int(w.group(1)), int(h.group(1))
    return None


def import_temugeb(folder: str | os.PathLike[str], *, unit_m: float,
                   size: tuple[int, int] | None = None) -> Rig:
    """Read TemugeB's ``cameraN_intrinsics.dat`` + ``cameraN_rot_trans.dat`` from a folder.

    Parameters
    ----------
    unit_m : float
        Metres per unit of T (0.01 when ``checkerboard_box_size_scale`` was in cm).
    size : (width, height), optional
        Needed when no ``calibration_settings.yaml`` is in the folder or its parent.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise CalibrationError(f"{folder}: expected a folder with camera0_intrinsics.dat, "
                               f"camera0_rot_trans.dat, ...")
    if not unit_m > 0:
        raise CalibrationError(f"unit_m must be positive metres per file unit, got {unit_m}")
    ids = sorted(int(m.group(1)) for p in folder.iterdir()
                 if (m := re.fullmatch(r"camera(\d+)_intrinsics\.dat", p.name)))
    if not ids:
        raise CalibrationError(f"{folder}: no cameraN_intrinsics.dat files found")
    size = size or _settings_size(folder)
    if size is None:
        raise CalibrationError(f"{folder}: image size unknown (no calibration_settings.yaml "
                               f"with frame_width/frame_height); give --size WxH")
    cams = []
    for i in ids:
        ipath, epath = folder / f"camera{i}_intrinsics.dat", folder / f"camera{i}_rot_trans.dat"
        intr, extr = _read_blocks(ipath), _read_blocks(epath)
        K = _block(intr, "intrinsic", (3, 3), ipath)
        dist = np.array([v for row in intr.get("distortion", [[0.0] * 5]) for v in row])
        R = _block(extr, "r", (3, 3), epath)
        if not np.allclose(R @ R.T, np.eye(3), atol=1e-4):
            raise CalibrationError(f"{epath}: R is not a rotation matrix")
        T = _block(extr, "t", (3,), epath) * unit_m
        cams.append(Camera(f"camera{i}", size, K, dist, cv2.Rodrigues(R)[0].ravel(), T))
    return Rig(cams, world_frame=f"camera {cams[0].name}", up_axis=estimate_up_axis(cams),
               metadata={"source": f"temugeb:{folder.name}"})
