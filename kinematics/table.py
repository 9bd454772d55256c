"""``angles.csv``: the joint angles of a session, one row per ``pose3d.csv`` row.

Format: ``frame,time_s``, then one column per angle of `kinematics.angles.ANGLE_NAMES`
(degrees, two decimals; empty where undefined), then one ``{angle}_confidence`` column per
angle (0..1, the lowest confidence of the landmarks the angle needs). Written whole through a
temporary file and a rename, so a crash leaves the previous file or none.
"""

from __future__ import annotations

import csv
import io
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from iaso.errors import InputFileError, RecordingError
from iaso.privacy import output_file
from kinematics.angles import ANGLE_NAMES, N_ANGLES

FloatArray = npt.NDArray[np.float64]
ANGLES_FILE = "angles.csv"


def confidence_column(angle: str) -> str:
    """``left_knee_flexion_deg`` -> ``left_knee_flexion_confidence``."""
    return angle.removesuffix("_deg") + "_confidence"


def angles_columns() -> list[str]:
    """Header of ``angles.csv``."""
    return ["frame", "time_s", *ANGLE_NAMES, *(confidence_column(a) for a in ANGLE_NAMES)]


@dataclass
class AnglesTable:
    """An ``angles.csv`` in memory.

    Attributes
    ----------
    frame : ndarray of shape (N,), int
    time_s : ndarray of shape (N,)
    degrees : ndarray of shape (N, K)
        Columns in `ANGLE_NAMES` order; NaN where undefined.
    confidence : ndarray of shape (N, K)
        0..1, same columns.
    """

    frame: npt.NDArray[np.int64]
    time_s: FloatArray
    degrees: FloatArray
    confidence: FloatArray

    def __len__(self) -> int:
        return int(self.frame.shape[0])

    def column(self, name: str) -> FloatArray:
        """One angle's values (N,) by its name (``left_knee_flexion_deg``)."""
        return self.degrees[:, ANGLE_NAMES.index(name)]


def write_angles(path: str | os.PathLike[str], table: AnglesTable) -> None:
    """Write ``table`` to ``path`` (temporary file + rename); `RecordingError` if it cannot."""
    path = Path(path)
    k = table.degrees.shape[1]
    line = ",".join(["%d", "%.6f", *["%.2f"] * (2 * k)]) + "\n"
    rows = np.column_stack([table.frame, table.time_s, table.degrees, table.confidence])
    try:
        with output_file(path) as tmp, open(tmp, "w", encoding="utf-8", newline="") as fh:
            fh.write(",".join(angles_columns()) + "\n")
            # "%.2f" writes NaN as "nan"; the file's missing value is an empty cell
            fh.writelines((line % tuple(r)).replace("nan", "") for r in rows)
            fh.flush()
            os.fsync(fh.fileno())
    except OSError as err:
        raise RecordingError(f"{path}: cannot write ({err.strerror})") from err


def read_angles(path: str | os.PathLike[str]) -> AnglesTable:
    """Read an ``angles.csv``; `InputFileError` naming the file, row and column at fault."""
    path = Path(path)
    try:
        rows = list(csv.reader(io.StringIO(path.read_text(encoding="utf-8"))))
    except (OSError, UnicodeDecodeError) as err:
        raise InputFileError(f"{path}: cannot read ({err})") from err
    wanted = angles_columns()
    header = [h.strip() for h in rows[0]] if rows else []
    missing = [c for c in wanted if c not in header]
    if missing:
        raise InputFileError(f"{path}: missing column(s) {', '.join(missing[:3])}"
                             + (" ..." if len(missing) > 3 else ""))
    where = [header.index(c) for c in wanted]
    data = np.full((len(rows) - 1, len(wanted)), np.nan)
    for i, row in enumerate(rows[1:]):
        for j, k in enumerate(where):
            cell = row[k].strip() if k < len(row) else ""
            if cell:
                try:
                    data[i, j] = float(cell)
                except ValueError as err:
                    raise InputFileError(f"{path}: row {i + 2}, column {wanted[j]}: expected "
                                         f"a number, got {cell!r}") from err
    if np.isnan(data[:, 0]).any():
        raise InputFileError(f"{path}: column frame has empty cells")
    return AnglesTable(data[:, 0].astype(np.int64), data[:, 1], data[:, 2:2 + N_ANGLES],
                       data[:, 2 + N_ANGLES:])
