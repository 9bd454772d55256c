"""Importers from other tools' calibration files into a `Rig`.

Qualisys (``.qca.txt``, QTM XML export)
    Per camera ``<transform x y z r11..r33>``: camera position in the world in millimetres
    and a rotation whose rows are the camera axes in world coordinates, with the camera
    looking along its -z axis and y up (the OpenGL convention). OpenCV looks along +z with
    y down, so world->camera is ``R = diag(1, -1, -1) @ [r]`` and ``t = -R @ (x, y, z) / 1000``.
    ``<intrinsic>`` values are in 1/64 pixel (``sensorMaxU`` = 64 * (width - 1)); the principal
    point is relative to the sensor, so the video window's ``left``/``top`` are subtracted.
    Distortion is Brown's model in normalised coordinates, as OpenCV's (k1, k2, p1, p2, k3).
    The lab frame is Z-up. These conventions are checked by reprojecting triangulated
    MediaPipe landmarks of the demo (tests/calibration/test_importers.py).
bodypose3d (TemugeB; ``c0.dat``, ``rot_trans_c0.dat``, ...)
    ``intrinsic:`` 3x3 + ``distortion:`` 5 values; ``R:`` 3x3 + ``T:`` 3 values, world->camera.
    The files do not record their length unit (it is the unit the board was measured in), so
    the caller states metres per unit. The up axis is estimated from the cameras' own "up".
"""

from __future__ import annotations

import logging
import os
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import cv2
import numpy as np

from iaso.errors import CalibrationError
from iaso.rig import Camera, Rig

log = logging.getLogger(__name__)

_QUALISYS_TO_OPENCV = np.diag([1.0, -1.0, -1.0])
_AXES = {"+x": (0, 1), "-x": (0, -1), "+y": (1, 1), "-y": (1, -1), "+z": (2, 1), "-z": (2, -1)}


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
    return Camera(name, (width, height), K, dist, cv2.Rodrigues(R)[0].ravel(), t)


def import_qualisys(path: str | os.PathLike[str]) -> Rig:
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


def _read_blocks(path: Path) -> dict[str, list[list[float]]]:
    """Parse ``label:`` followed by rows of numbers."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError as err:
        raise CalibrationError(f"{path}: file not found") from err
    except (OSError, UnicodeDecodeError) as err:
        raise CalibrationError(f"{path}: cannot read ({err})") from err
    blocks: dict[str, list[list[float]]] = {}
    current = None
    for n, line in enumerate(text.splitlines(), 1):
        line = line.strip()
        if not line:
            continue
        if re.fullmatch(r"[A-Za-z_ ]+:", line):
            current = line[:-1].strip().lower()
            blocks[current] = []
            continue
        if current is None:
            raise CalibrationError(f"{path}: line {n}: numbers before any 'label:' line")
        try:
            blocks[current].append([float(v) for v in line.split()])
        except ValueError as err:
            raise CalibrationError(f"{path}: line {n}: expected numbers, got {line!r}") from err
    return blocks


def _block(blocks, key: str, shape: tuple[int, ...], path: Path) -> np.ndarray:
    if key not in blocks:
        raise CalibrationError(f"{path}: '{key}:' block is missing")
    flat = [v for row in blocks[key] for v in row]
    if len(flat) != int(np.prod(shape)):
        raise CalibrationError(
            f"{path}: '{key}:' must have {int(np.prod(shape))} numbers, got {len(flat)}"
        )
    return np.array(flat).reshape(shape)


def estimate_up_axis(cameras: list[Camera]) -> str:
    """The world axis closest to the cameras' mean "up" (-y of each camera)."""
    up = np.mean([-c.rotation_matrix[1] for c in cameras], axis=0)
    axis = int(np.argmax(np.abs(up)))
    return ("+" if up[axis] > 0 else "-") + "xyz"[axis]


def import_bodypose3d(
    folder: str | os.PathLike[str], *, unit_m: float, size: tuple[int, int] = (720, 720),
) -> Rig:
    """Read bodypose3d's ``cN.dat`` + ``rot_trans_cN.dat`` pairs from a folder.

    Parameters
    ----------
    unit_m : float
        Metres per unit of the files' translations (0.01 if the board was measured in cm).
    size : (width, height)
        Image size the cameras were calibrated at (bodypose3d crops to 720x720).
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise CalibrationError(f"{folder}: expected a folder with c0.dat, rot_trans_c0.dat, ...")
    if not unit_m > 0:
        raise CalibrationError(f"unit_m must be positive metres per file unit, got {unit_m}")
    ids = sorted(int(m.group(1)) for p in folder.iterdir()
                 if (m := re.fullmatch(r"c(\d+)\.dat", p.name)))
    if not ids:
        raise CalibrationError(f"{folder}: no cN.dat intrinsics files found")
    cams = []
    for i in ids:
        intr = _read_blocks(folder / f"c{i}.dat")
        extr = _read_blocks(folder / f"rot_trans_c{i}.dat")
        K = _block(intr, "intrinsic", (3, 3), folder / f"c{i}.dat")
        dist = np.array([v for row in intr.get("distortion", [[0.0] * 5]) for v in row])
        R = _block(extr, "r", (3, 3), folder / f"rot_trans_c{i}.dat")
        T = _block(extr, "t", (3,), folder / f"rot_trans_c{i}.dat") * unit_m
        if not np.allclose(R @ R.T, np.eye(3), atol=1e-4):
            raise CalibrationError(f"{folder / f'rot_trans_c{i}.dat'}: R is not a rotation matrix")
        cams.append(Camera(f"c{i}", size, K, dist, cv2.Rodrigues(R)[0].ravel(), T))
    up = estimate_up_axis(cams)
    log.info("bodypose3d files carry no up axis; estimated %s from the cameras' orientation", up)
    return Rig(cams, world_frame="bodypose3d calibration board", up_axis=up,
               metadata={"source": f"bodypose3d:{folder.name}"})


IMPORTERS = {"qualisys": import_qualisys, "bodypose3d": import_bodypose3d}


def _from_formats(name: str):
    """An importer defined in `calibration.formats` (imported on use: it imports this module)."""

    def load(*args, **kwargs) -> Rig:
        from calibration import formats

        return getattr(formats, name)(*args, **kwargs)

    load.__name__ = name
    load.__doc__ = f"See `calibration.formats.{name}`."
    return load


IMPORTERS.update({
    "caliscope": _from_formats("import_caliscope"),
    "temugeb": _from_formats("import_temugeb"),
    "opencv-yaml": _from_formats("load_opencv_yaml"),
})
