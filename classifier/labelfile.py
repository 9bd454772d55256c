"""Reading reference label files and predicted-label tables for evaluation.

Two label layouts are accepted: frame ranges ``first_frame,last_frame,label`` and one row
per frame ``frame,label`` (other columns ignored). Labels are sitting|standing|transition.
"""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path

import numpy as np
import numpy.typing as npt

from iaso.errors import InputFileError

REFERENCE_LABELS = ("sitting", "standing", "transition")


def _rows(path: Path) -> tuple[list[str], list[list[str]]]:
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise InputFileError(f"{path}: cannot read ({err})") from err
    rows = [r for r in csv.reader(io.StringIO(text)) if r]
    if not rows:
        raise InputFileError(f"{path}: empty file, expected a CSV header")
    return [h.strip() for h in rows[0]], rows[1:]


def _int(cell: str, path: Path, row: int, col: str) -> int:
    try:
        return int(float(cell))
    except ValueError as err:
        raise InputFileError(f"{path}: row {row}, column {col}: expected a frame number, "
                             f"got {cell!r}") from err


def read_reference_labels(path: str | os.PathLike[str]) -> dict[int, str]:
    """Reference label of every labelled frame, as ``{frame: label}``."""
    path = Path(path)
    header, body = _rows(path)
    if "label" not in header:
        raise InputFileError(f"{path}: missing column label")
    li = header.index("label")
    out: dict[int, str] = {}
    ranges = "first_frame" in header and "last_frame" in header
    if not ranges and "frame" not in header:
        raise InputFileError(f"{path}: expected columns first_frame,last_frame,label or "
                             "frame,label")
    for n, r in enumerate(body, start=2):
        label = r[li].strip() if li < len(r) else ""
        if label not in REFERENCE_LABELS:
            raise InputFileError(f"{path}: row {n}, column label: expected "
                                 f"{'|'.join(REFERENCE_LABELS)}, got {label!r}")
        if ranges:
            a = _int(r[header.index("first_frame")], path, n, "first_frame")
            b = _int(r[header.index("last_frame")], path, n, "last_frame")
            if b < a:
                raise InputFileError(f"{path}: row {n}: last_frame {b} before first_frame {a}")
            out.update(dict.fromkeys(range(a, b + 1), label))
        else:
            out[_int(r[header.index("frame")], path, n, "frame")] = label
    return out


def read_predictions(path: str | os.PathLike[str]) -> tuple[npt.NDArray[np.int64],
                                                            npt.NDArray[np.str_]]:
    """``frame`` and ``posture`` columns of a predictions CSV (a labelled ``pose3d.csv``)."""
    path = Path(path)
    header, body = _rows(path)
    for col in ("frame", "posture"):
        if col not in header:
            raise InputFileError(f"{path}: missing column {col} (label it first with "
                                 "'iaso classify')")
    fi, pi = header.index("frame"), header.index("posture")
    frames = np.array([_int(r[fi], path, n, "frame") for n, r in enumerate(body, start=2)],
                      dtype=np.int64)
    labels = np.array([r[pi].strip() if pi < len(r) else "" for r in body], dtype="<U8")
    return frames, labels


def align(frames: npt.NDArray[np.int64], reference: dict[int, str]) -> npt.NDArray[np.str_]:
    """Reference label for each predicted frame (``""`` where the frame is not labelled)."""
    return np.array([reference.get(int(f), "") for f in frames], dtype="<U10")
