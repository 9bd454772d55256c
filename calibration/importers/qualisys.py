"""Qualisys QTM calibration export (``.qca.txt``, XML) into a `Rig`.

Per camera ``<transform x y z r11..r33>``: camera position in the world in millimetres
and a rotation whose rows are the camera axes in world coordinates, with the camera
looking along its -z axis and y up (the OpenGL convention). OpenCV looks along +z with
y down, so world->camera is ``R = diag(1, -1, -1) @ [r]`` and ``t = -R @ (x, y, z) / 1000``.
``<intrinsic>`` values are in 1/64 pixel (``sensorMaxU`` = 64 * (width - 1)); the principal
point is relative to the sensor, so the video window's ``left``/``top`` are subtracted.
Distortion is Brown's model in normalised coordinates, as OpenCV's (k1, k2, p1, p2, k3).
The lab frame is Z-up. These conventions are checked by reprojecting triangulated
MediaPipe landmarks of the demo (tests/calibration/importers/test_qualisys.py).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from iaso.errors import CalibrationError
from iaso.rig import Camera, Rig

_QUALISYS_TO_OPENCV = np.diag([1.0, -1.0, -1.0])


def _attr(el: ET.Element, key: str, where: str) -> float:
    if key not in el.attrib:
        raise CalibrationError(f"{where}: attribute {key} is missing")
    try:
        return float(el.attrib[key])
    except ValueError as err:
        raise CalibrationError(
            f"{where}: attribute {key} must be a number, got {el.attrib[key]!r}"
        ) from err


def _child(el: ET.Element, tag: str, where: str) -> ET.Element:
    found = el.find(tag)
    if found is None:
        raise CalibrationError(f"{where}: <{tag}> is missing")
    return found


def _qualisys_camera(cam: ET.Element, where: str) -> Camera:
    name = cam.attrib.get("serial", where)
    where = f"{where} (camera {name})"
    fov = _child(cam, "fov_video", where)
    left, top = _attr(fov, "left", where), _attr(fov, "top", where)
    width = int(_attr(fov, "right", where) - left + 1)
    height = int(_attr(fov, "bottom", where) - top + 1)
    intr = _child(cam, "intrinsic", where)
    fu, fv = (_attr(intr, k, where) / 64 for k in ("focalLengthU", "focalLengthV"))
    cu = _attr(intr, "centerPointU", where) / 64 - left
    cv = _attr(intr, "centerPointV", where) / 64 - top
    K = np.array([[fu, 0.0, cu], [0.0, fv, cv], [0.0, 0.0, 1.0]])
    dist = np.array([_attr(intr, k, where) for k in (
        "radialDistortion1", "radialDistortion2", "tangentalDistortion1",
        "tangentalDistortion2", "radialDistortion3")])
    tr = _child(cam, "transform", where)
    rows = np.array([[_attr(tr, f"r{i}{j}", where) for j in "123"] for i in "123"])
    if not np.allclose(rows @ rows.T, np.eye(3), atol=1e-4):
        raise CalibrationError(f"{where}: <transform> r11..r33 is not a rotation matrix")
    position_m = np.array([_attr(tr, k, where) for k in "xyz"]) / 1000.0
    R = _QUALISYS_TO_OPENCV @ rows
    t = -R @ position_m
    return Camera(name, (width, height), K, dist, Rotation.from_matrix(R).as_rotvec(), t)


def read(path: str | os.PathLike[str]) -> Rig:
    """Read a Qualisys QTM calibration export (``.qca.txt``)."""
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except FileNotFoundError as err:
        raise CalibrationError(f"{path}: calibration file not found") from err
    except (ET.ParseError, OSError) as err:
        raise CalibrationError(f"{path}: not a Qualisys XML calibration ({err})") from err
    cams = root.findall("cameras/camera")
    if not cams:
        raise CalibrationError(f"{path}: no <cameras>/<camera> elements")
    active = [c for c in cams if c.attrib.get("active", "1") != "0"]
    rig = Rig([_qualisys_camera(c, str(path)) for c in active], world_frame="qualisys lab",
              up_axis="+z", metadata={"source": f"qualisys:{path.name}"})
    return rig
