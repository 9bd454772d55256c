"""What a camera's calibration values must be, checked once when a calibration is read.

A calibration that parses but is not a camera (a ``[0, 0, 0]`` last matrix row, a rotation
that is not one, a principal point off the image, millimetres where metres are meant) used to
give a take with every 3D point missing, or a traceback deep in the triangulation. Each rule
here names the file, the camera table and the field, what was found and what was expected::

    rig.toml: [cam_1].matrix last row must be [0, 0, 1], got [0, 0, 0]
    rig.toml: [cam_0].rotation is not a rotation: R @ R.T differs from I by 0.5
    rig.toml: [cam_0].translation puts the camera 2500 m from the origin; it must be in
        metres (millimetres?)

Rules (OpenCV's pinhole model, aniposelib's schema; see `calibration.toml_io`):

- ``size``: two positive whole numbers up to `MAX_SIZE_PX`.
- ``matrix``: ``[[fx, s, cx], [0, fy, cy], [0, 0, 1]]``, focal lengths positive and below
  `MAX_FOCAL_PX`, the principal point on the image.
- ``distortions``: 4, 5, 8, 12 or 14 finite values, each within ``±MAX_DISTORTION``.
- ``rotation``: a Rodrigues vector of at most one turn (radians: larger ones are degrees),
  or a 3x3 rotation matrix (orthonormal within `ORTHONORMAL_TOL`, determinant +1).
- ``translation``: metres, the camera within `MAX_DISTANCE_M` of the origin.
- camera names: non-empty text, unique in the file.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from iaso.errors import CalibrationError

MAX_SIZE_PX = 100_000
MAX_FOCAL_PX = 1e6
MAX_DISTORTION = 1e3
ORTHONORMAL_TOL = 1e-3  # text files round rotation matrices to a few decimals
MAX_DISTANCE_M = 100.0
DISTORTION_LENGTHS = (4, 5, 8, 12, 14)
FloatArray = npt.NDArray[np.float64]


def _fmt(values: FloatArray) -> str:
    return "[" + ", ".join(f"{v:g}" for v in np.ravel(values)) + "]"


def check_size(size: FloatArray, where: str) -> tuple[int, int]:
    """(width, height) from two positive whole numbers."""
    if (size <= 0).any() or (size != np.round(size)).any() or (size > MAX_SIZE_PX).any():
        raise CalibrationError(f"{where} must be two positive integers [width, height] up to "
                               f"{MAX_SIZE_PX}, got {_fmt(size)}")
    return int(size[0]), int(size[1])


def check_matrix(K: FloatArray, size: tuple[int, int], where: str) -> None:
    """The intrinsic matrix of a pinhole camera of ``size`` (width, height)."""
    if not np.allclose(K[2], [0.0, 0.0, 1.0], rtol=0.0, atol=1e-9):
        raise CalibrationError(f"{where} last row must be [0, 0, 1], got {_fmt(K[2])}")
    if K[1, 0] != 0.0:
        raise CalibrationError(f"{where}[1][0] must be 0, got {K[1, 0]:g}")
    fx, fy = K[0, 0], K[1, 1]
    if not (0 < fx < MAX_FOCAL_PX and 0 < fy < MAX_FOCAL_PX):
        raise CalibrationError(f"{where} must have positive focal lengths below "
                               f"{MAX_FOCAL_PX:g} px, got fx {fx:g}, fy {fy:g}")
    w, h = size
    cx, cy = K[0, 2], K[1, 2]
    if not (0 <= cx <= w and 0 <= cy <= h):
        raise CalibrationError(f"{where} principal point ({cx:g}, {cy:g}) is off the "
                               f"{w}x{h} image")


def check_distortions(dist: FloatArray, where: str) -> None:
    if dist.size not in DISTORTION_LENGTHS:
        raise CalibrationError(f"{where} must have 4, 5, 8, 12 or 14 values, got {dist.size}")
    if not np.isfinite(dist).all():
        raise CalibrationError(f"{where} contains NaN or infinity")
    if (np.abs(dist) > MAX_DISTORTION).any():
        raise CalibrationError(f"{where} values must be within ±{MAX_DISTORTION:g} (OpenCV's "
                               f"model), got {_fmt(dist)}")


def rotation_vector(rot: FloatArray, where: str) -> FloatArray:
    """The Rodrigues vector (3,) of ``rot``: a vector of at most one turn, or a rotation
    matrix (3, 3); anything else is refused."""
    if rot.shape == (3, 3):
        return _from_matrix(rot, where)
    if float(np.linalg.norm(rot)) > 2 * np.pi + 1e-6:
        raise CalibrationError(f"{where} must be a rotation vector in radians (at most one "
                               f"turn, 6.28 long), got {_fmt(rot)}: degrees?")
    return rot


def _from_matrix(R: FloatArray, where: str) -> FloatArray:
    from scipy.spatial.transform import Rotation

    off = float(np.abs(R @ R.T - np.eye(3)).max())
    if off > ORTHONORMAL_TOL:
        raise CalibrationError(f"{where} is not a rotation: R @ R.T differs from I by "
                               f"{off:.3g}")
    if np.linalg.det(R) < 0:
        raise CalibrationError(f"{where} is a reflection (determinant -1), not a rotation")
    u, _, vt = np.linalg.svd(R)  # the nearest rotation to the rounded one
    return Rotation.from_matrix(u @ vt).as_rotvec()


def check_translation(t: FloatArray, where: str) -> None:
    """World-to-camera metres: its length is the camera's distance from the origin."""
    distance = float(np.linalg.norm(t))
    if distance > MAX_DISTANCE_M:
        raise CalibrationError(f"{where} puts the camera {distance:g} m from the origin; it "
                               "must be in metres (millimetres?)")


def check_name(name: object, where: str) -> str:
    if not isinstance(name, str) or not name.strip():
        raise CalibrationError(f"{where} must be non-empty text, got {name!r}")
    return name


def check_unique_names(names: list[str], tables: list[str], where: str) -> None:
    """Camera names identify cameras (sources are matched to them): no two alike."""
    seen: dict[str, str] = {}
    for name, table in zip(names, tables, strict=True):
        if name in seen:
            raise CalibrationError(f"{where}: camera names must be unique: [{seen[name]}] and "
                                   f"[{table}] are both named {name!r}")
        seen[name] = table
