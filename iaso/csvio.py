"""Reading and writing the per-frame CSV tables of a session (``pose3d.csv``, ``pose2d_camN.csv``).

Formats (missing values are empty cells; readers ignore extra columns, accept landmarks
whose columns are absent or entirely empty, and drop a final row cut short by a crash):

``pose3d.csv``
    ``frame,time_s,unix_time``, then per landmark in MediaPipe order
    ``{name}_x,{name}_y,{name}_z`` (metres), then per landmark ``{name}_err_px,{name}_ncams``,
    then optional extra columns (``posture``, ``posture_confidence``, ...).
``pose2d_camN.csv``
    ``frame,time_s``, then per landmark ``{name}_x,{name}_y,{name}_v`` (pixels, visibility).
"""

from __future__ import annotations

import csv
import io
import os
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from iaso.errors import InputFileError, RecordingError
from iaso.skeleton import LANDMARK_NAMES, N_LANDMARKS

FloatArray = npt.NDArray[np.float64]

POSE3D_BASE = ("frame", "time_s", "unix_time")
POSE2D_BASE = ("frame", "time_s")


def pose3d_columns(extra: Sequence[str] = ()) -> list[str]:
    """Header of ``pose3d.csv``: base, xyz per landmark, error/ncams per landmark, extras."""
    cols = list(POSE3D_BASE)
    cols += [f"{n}_{a}" for n in LANDMARK_NAMES for a in ("x", "y", "z")]
    cols += [f"{n}_{a}" for n in LANDMARK_NAMES for a in ("err_px", "ncams")]
    return cols + list(extra)


def pose2d_columns() -> list[str]:
    """Header of ``pose2d_camN.csv``."""
    return list(POSE2D_BASE) + [f"{n}_{a}" for n in LANDMARK_NAMES for a in ("x", "y", "v")]


def _fmt(value: float, digits: int) -> str:
    if value != value:  # NaN
        return ""
    return f"{value:.{digits}g}"


@dataclass
class Pose3DTable:
    """A ``pose3d.csv`` in memory.

    Attributes
    ----------
    frame : ndarray of shape (N,), int
    time_s : ndarray of shape (N,)
        Session time line in seconds.
    unix_time : ndarray of shape (N,)
        Wall-clock capture time (NaN when unknown).
    points : ndarray of shape (N, 33, 3)
        Metres in the session's world frame; NaN where missing.
    err_px : ndarray of shape (N, 33)
        Mean reprojection error over the views used; NaN where not triangulated.
    ncams : ndarray of shape (N, 33)
        Views used (0 where missing, 1 where filled from one camera).
    extra : dict of str to list of str
        Extra columns by name, as text (``posture`` etc.).
    """

    frame: npt.NDArray[np.int64]
    time_s: FloatArray
    unix_time: FloatArray
    points: FloatArray
    err_px: FloatArray
    ncams: npt.NDArray[np.int64]
    extra: dict[str, list[str]] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.frame.shape[0])

    @classmethod
    def empty_like(cls, n: int) -> Pose3DTable:
        return cls(
            frame=np.arange(n, dtype=np.int64), time_s=np.full(n, np.nan),
            unix_time=np.full(n, np.nan), points=np.full((n, N_LANDMARKS, 3), np.nan),
            err_px=np.full((n, N_LANDMARKS), np.nan),
            ncams=np.zeros((n, N_LANDMARKS), dtype=np.int64),
        )


@dataclass
class Pose2DTable:
    """A ``pose2d_camN.csv`` in memory; ``keypoints`` of shape (N, 33, 3): x, y (px), visibility."""

    frame: npt.NDArray[np.int64]
    time_s: FloatArray
    keypoints: FloatArray

    def __len__(self) -> int:
        return int(self.frame.shape[0])


def pose3d_row(
    frame: int, time_s: float, unix_time: float, points: FloatArray, err_px: FloatArray,
    ncams: npt.ArrayLike, extra: Sequence[str] = (),
) -> list[str]:
    """One ``pose3d.csv`` row as text cells; arrays of shape (33, 3), (33,), (33,)."""
    cells = [str(int(frame)), _fmt(time_s, 10), _fmt(unix_time, 16)]
    cells += [_fmt(v, 7) for v in np.asarray(points, dtype=float).reshape(-1)]
    err = np.asarray(err_px, dtype=float)
    nc = np.asarray(ncams)
    for i in range(N_LANDMARKS):
        cells.append(_fmt(err[i], 5))
        cells.append(str(int(nc[i])) if nc[i] > 0 else "")
    return cells + list(extra)


def pose2d_row(frame: int, time_s: float, keypoints: FloatArray) -> list[str]:
    """One ``pose2d_camN.csv`` row; ``keypoints`` of shape (33, 3)."""
    kp = np.asarray(keypoints, dtype=float).reshape(-1)
    return [str(int(frame)), _fmt(time_s, 10)] + [_fmt(v, 8) for v in kp]


class CsvWriter:
    """Append rows to a CSV, flushing to the OS at least every ``flush_interval_s``.

    A ``kill -9`` then loses at most the rows of the last interval; the reader drops a
    final partial row. Use as a context manager.
    """

    def __init__(self, path: Path, header: Sequence[str], *, flush_interval_s: float = 0.5):
        self.path = Path(path)
        try:
            self._fh = open(self.path, "w", newline="", encoding="utf-8")  # noqa: SIM115
        except OSError as err:
            raise RecordingError(f"{self.path}: cannot create file ({err.strerror})") from err
        self._csv = csv.writer(self._fh, lineterminator="\n")
        self._interval = flush_interval_s
        self._last_flush = time.monotonic()
        self.rows = 0
        self._write(header)
        self.flush()

    def _write(self, cells: Sequence[str]) -> None:
        try:
            self._csv.writerow(cells)
        except OSError as err:
            raise RecordingError(f"{self.path}: write failed ({err.strerror})") from err

    def write(self, cells: Sequence[str]) -> None:
        self._write(cells)
        self.rows += 1
        if time.monotonic() - self._last_flush >= self._interval:
            self.flush()

    def flush(self) -> None:
        try:
            self._fh.flush()
        except OSError as err:
            raise RecordingError(f"{self.path}: write failed ({err.strerror})") from err
        self._last_flush = time.monotonic()

    def close(self) -> None:
        if not self._fh.closed:
            try:
                self.flush()
                os.fsync(self._fh.fileno())
            finally:
                self._fh.close()

    def __enter__(self) -> CsvWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass
class _Cells:
    """A CSV's header and its body's columns: numbers (NaN where empty) and kept text."""

    header: list[str]
    n_rows: int
    numbers: dict[str, FloatArray]
    text: dict[str, list[str]]

    def column(self, name: str) -> FloatArray:
        """Column ``name`` as numbers; all NaN when the file has no such column."""
        got = self.numbers.get(name)
        return np.full(self.n_rows, np.nan) if got is None else got

    def landmarks(self, suffixes: Sequence[str]) -> FloatArray:
        """``{name}_{suffix}`` of every landmark, shape (n_rows, 33, len(suffixes))."""
        cols = [self.column(f"{n}_{s}") for n in LANDMARK_NAMES for s in suffixes]
        if not self.n_rows:
            return np.zeros((0, N_LANDMARKS, len(suffixes)))
        return np.stack(cols, axis=1).reshape(self.n_rows, N_LANDMARKS, len(suffixes))


def _read_cells(path: Path, required: Iterable[str], numeric: set[str],
                keep_text: bool) -> _Cells:
    """Read a table; columns in ``numeric`` as numbers, the others as text if ``keep_text``.

    Well-formed files are parsed by pandas' C reader; anything else (a row longer than the
    header, a cell that is not a number) goes cell by cell, which names the row and column
    at fault.
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError as err:
        raise InputFileError(f"{path}: file not found") from err
    except OSError as err:
        raise InputFileError(f"{path}: cannot read ({err})") from err
    nl = data.find(b"\n")
    try:
        first = (data if nl < 0 else data[:nl]).decode("utf-8")
    except UnicodeDecodeError as err:
        raise InputFileError(f"{path}: cannot read as UTF-8 text ({err})") from err
    header = [h.strip() for h in next(csv.reader([first]), [])] if first.strip() else []
    if not header:
        raise InputFileError(f"{path}: empty file, expected a CSV header")
    missing = [c for c in required if c not in header]
    if missing:
        raise InputFileError(f"{path}: missing column(s) {', '.join(missing)}")
    # A crash can cut the last line short: drop it if it has fewer cells than the header.
    end = len(data)
    while end and data[end - 1] in b"\r\n":
        end -= 1
    start = data.rfind(b"\n", 0, end) + 1
    if start > 0 and (not data.endswith(b"\n")
                      or data.count(b",", start, end) < len(header) - 1):
        data = data[:start]
    kept = [h for h in header if h in numeric or keep_text]
    try:
        return _parse_fast(data, header, kept, numeric)
    except ValueError:
        pass  # malformed somewhere (or not UTF-8): the cell-by-cell reader says where
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise InputFileError(f"{path}: cannot read as UTF-8 text ({err})") from err
    lines = [line for line in text.split("\n")[1:] if line.strip()]
    return _parse_cells(path, header, lines, [j for j, h in enumerate(header) if h in numeric],
                        [j for j, h in enumerate(header) if h not in numeric and keep_text])


def _parse_fast(data: bytes, header: list[str], kept: list[str], numeric: set[str]) -> _Cells:
    import pandas as pd

    if len(set(header)) != len(header):
        raise ValueError("repeated column names")
    frame = pd.read_csv(
        io.BytesIO(data), usecols=kept, engine="c", keep_default_na=False, encoding="utf-8",
        na_values={h: [""] for h in kept if h in numeric},
        dtype={h: np.float64 if h in numeric else str for h in kept})
    numbers = {h: frame[h].to_numpy(np.float64) for h in kept if h in numeric}
    texts = {h: frame[h].tolist() for h in kept if h not in numeric}
    return _Cells(header, len(frame), numbers, texts)


def _parse_cells(path: Path, header: list[str], lines: list[str], nums: list[int],
                 texts: list[int]) -> _Cells:
    body = list(csv.reader(lines))
    numbers = {}
    for j in nums:
        out = np.empty(len(body))
        for i, row in enumerate(body):
            cell = row[j].strip() if j < len(row) else ""
            if cell == "":
                out[i] = np.nan
                continue
            try:
                out[i] = float(cell)
            except ValueError as err:
                raise InputFileError(f"{path}: row {i + 2}, column {header[j]}: expected a "
                                     f"number, got {cell!r}") from err
        numbers[header[j]] = out
    text = {header[j]: [row[j] if j < len(row) else "" for row in body] for j in texts}
    return _Cells(header, len(body), numbers, text)


def read_pose3d(path: str | os.PathLike[str]) -> Pose3DTable:
    """Read a ``pose3d.csv`` of any origin. Raises `InputFileError` naming file and column."""
    path = Path(path)
    cells = _read_cells(path, ("frame", "time_s"), set(pose3d_columns()), keep_text=True)
    if not any(c.endswith(("_x", "_y", "_z")) and c[:-2] in LANDMARK_NAMES
               for c in cells.header):
        raise InputFileError(
            f"{path}: no landmark columns found, expected e.g. left_hip_x,left_hip_y,left_hip_z"
        )
    frame = cells.column("frame")
    if np.isnan(frame).any():
        raise InputFileError(f"{path}: column frame has empty cells")
    return Pose3DTable(
        frame=frame.astype(np.int64),
        time_s=cells.column("time_s"),
        unix_time=cells.column("unix_time"),
        points=cells.landmarks(("x", "y", "z")),
        err_px=cells.landmarks(("err_px",))[..., 0],
        ncams=np.nan_to_num(cells.landmarks(("ncams",))[..., 0], nan=0.0).astype(np.int64),
        extra=cells.text,
    )


def read_pose2d(path: str | os.PathLike[str]) -> Pose2DTable:
    """Read a ``pose2d_camN.csv``."""
    cells = _read_cells(Path(path), ("frame", "time_s"), set(pose2d_columns()),
                        keep_text=False)
    return Pose2DTable(
        frame=cells.column("frame").astype(np.int64),
        time_s=cells.column("time_s"),
        keypoints=cells.landmarks(("x", "y", "v")),
    )


def write_pose3d(path: str | os.PathLike[str], table: Pose3DTable) -> None:
    """Write a whole table (offline rewrite); goes through a private temporary file and a
    rename (`iaso.privacy.output_file`)."""
    from iaso.privacy import output_file

    names = list(table.extra)
    with output_file(path) as tmp, CsvWriter(tmp, pose3d_columns(names)) as w:
        for i in range(len(table)):
            w.write(pose3d_row(
                table.frame[i], table.time_s[i], table.unix_time[i], table.points[i],
                table.err_px[i], table.ncams[i], [table.extra[n][i] for n in names],
            ))
