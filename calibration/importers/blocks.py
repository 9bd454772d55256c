"""The text files bodypose3d and TemugeB both write: ``label:`` lines, each followed by rows of
numbers (``intrinsic:`` 3x3 + ``distortion:`` 5 per camera; ``R:`` 3x3 + ``T:`` 3, world ->
camera, T in the unit the board was measured in)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from iaso.errors import CalibrationError
from iaso.rig import Camera


def read_blocks(path: Path) -> dict[str, list[list[float]]]:
    """Parse ``label:`` followed by rows of numbers: label (lower case) -> rows."""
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


def block(blocks: dict[str, list[list[float]]], key: str, shape: tuple[int, ...],
          path: Path) -> np.ndarray:
    """The numbers of block ``key`` as an array of ``shape``; `CalibrationError` naming
    ``path`` when it is missing or has another count."""
    if key not in blocks:
        raise CalibrationError(f"{path}: '{key}:' block is missing")
    flat = [v for row in blocks[key] for v in row]
    if len(flat) != int(np.prod(shape)):
        raise CalibrationError(
            f"{path}: '{key}:' must have {int(np.prod(shape))} numbers, got {len(flat)}"
        )
    return np.array(flat).reshape(shape)


def camera_from_blocks(name: str, size: tuple[int, int], intrinsics: Path, extrinsics: Path,
                       unit_m: float) -> Camera:
    """One camera from its intrinsics file and its ``R:``/``T:`` file, T scaled to metres."""
    intr, extr = read_blocks(intrinsics), read_blocks(extrinsics)
    K = block(intr, "intrinsic", (3, 3), intrinsics)
    dist = np.array([v for row in intr.get("distortion", [[0.0] * 5]) for v in row])
    R = block(extr, "r", (3, 3), extrinsics)
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-4):
        raise CalibrationError(f"{extrinsics}: R is not a rotation matrix")
    T = block(extr, "t", (3,), extrinsics) * unit_m
    return Camera(name, size, K, dist, Rotation.from_matrix(R).as_rotvec(), T)


def check_unit(unit_m: float) -> None:
    """`CalibrationError` unless ``unit_m`` (metres per file unit) is positive."""
    if not unit_m > 0:
        raise CalibrationError(f"unit_m must be positive metres per file unit, got {unit_m}")
