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


def read_predictions(path: str | os.PathLike[str]) -> tuple[
        npt.NDArray[np.int64], npt.NDArray[np.str_], npt.NDArray[np.float64]]:
    """``frame``, ``posture`` and (if present, else NaN) ``time_s`` columns of a labelled
    ``pose3d.csv`` or any CSV with those columns."""
    path = Path(path)
    header, body = _rows(path)
    for col in ("frame", "posture"):
        if col not in header:
            raise InputFileError(f"{path}: missing column {col} (label it first with "
                                 "'iaso classify')")
    fi, pi = header.index("frame"), header.index("posture")
    ti = header.index("time_s") if "time_s" in header else None
    frames = np.array([_int(r[fi], path, n, "frame") for n, r in enumerate(body, start=2)],
                      dtype=np.int64)
    labels = np.array([r[pi].strip() if pi < len(r) else "" for r in body], dtype="<U8")
    bad = sorted(set(labels) - {"sitting", "standing", "unknown"})
    if bad:
        raise InputFileError(f"{path}: column posture must be sitting|standing|unknown, got "
                             f"{', '.join(bad)}")
    t = np.full(len(body), np.nan)
    if ti is not None:
        for i, r in enumerate(body):
            try:
                t[i] = float(r[ti])
            except (ValueError, IndexError):
                t[i] = np.nan
    return frames, labels, t


def predictions_on_grid(
    frames: npt.NDArray[np.int64], labels: npt.NDArray[np.str_], t_s: npt.NDArray[np.float64],
    fps: float | None, where: str | os.PathLike[str],
) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.str_], float]:
    """Predictions on every frame from the first to the last (``unknown`` where a frame is
    absent), and the frame rate: ``fps`` if given, else from the median ``time_s`` step.

    Raises
    ------
    InputFileError
        No rows, frames not increasing, or no frame rate to be had.
    """
    if frames.size == 0:
        raise InputFileError(f"{where}: no predictions")
    if (np.diff(frames) <= 0).any():
        raise InputFileError(f"{where}: column frame must be increasing")
    if fps is None:
        ok = ~np.isnan(t_s)
        steps = np.diff(t_s[ok]) / np.diff(frames[ok]) if ok.sum() > 1 else np.array([])
        if steps.size == 0 or not np.median(steps) > 0:
            raise InputFileError(f"{where}: cannot tell the frame rate from time_s; give --fps")
        fps = float(1.0 / np.median(steps))
    if not fps > 0:
        raise InputFileError(f"{where}: frame rate must be positive, got {fps}")
    grid = np.arange(frames[0], frames[-1] + 1)
    out = np.full(grid.size, "unknown", dtype="<U8")
    out[frames - frames[0]] = labels
    return grid, out, float(fps)
