"""OpenCV ``cv::FileStorage`` calibration files (YAML or XML), read and written.

Written as ``camera_count`` plus one map per camera ``cam_N`` with ``name``,
``image_width``, ``image_height``, ``camera_matrix``, ``distortion_coefficients``, ``R``
(3x3, world -> camera) and ``T`` (3x1, metres), and ``world_frame`` / ``up_axis``. Read:
that layout, OpenCV's ``calibration.cpp`` output (top-level ``camera_matrix``,
``distortion_coefficients``, ``image_width``, ``image_height``) and ``stereo_calib.cpp``'s
``M1 D1 M2 D2`` (+ ``R T``, camera 1 <- camera 0, in board units: give ``unit_m``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from scipy.spatial.transform import Rotation

from calibration.toml_io import camera_from_dict
from iaso.errors import CalibrationError, RecordingError
from iaso.privacy import make_output_dir, output_file
from iaso.rig import Camera, Rig, estimate_up_axis


def write(rig: Rig, path: str | os.PathLike[str]) -> Path:
    """Write ``rig`` with ``cv::FileStorage`` (YAML, or XML if the name ends in .xml)."""
    path = Path(path)
    make_output_dir(path.parent)
    try:
        with output_file(path) as tmp:
            _write_storage(rig, tmp, path)
    except OSError as err:
        raise RecordingError(f"{path}: cannot write ({err.strerror})") from err
    return path


def _write_storage(rig: Rig, tmp: Path, path: Path) -> None:
    fs = cv2.FileStorage(str(tmp), cv2.FILE_STORAGE_WRITE)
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


def read(path: str | os.PathLike[str], *, unit_m: float | None = None,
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
                   _mat(fs.getNode("D2"), f"{path}: D2").ravel(),
                   Rotation.from_matrix(R).as_rotvec(), T)]
    return Rig(cams, world_frame="camera cam_0", up_axis="-y",
               metadata={"source": f"opencv-stereo_calib:{path.name}"})
