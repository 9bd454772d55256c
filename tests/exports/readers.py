"""Plain readers of the text formats, written from their specifications (not from the
writers), to read the exports back independently."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _num(cell: str) -> float:
    return float(cell)  # "NaN" included; an empty cell is an error


def read_trc(path: Path) -> dict:
    """A TRC file: header fields, labels, frame numbers, times and markers (N, M, 3)."""
    lines = Path(path).read_text().split("\n")
    keys, values = lines[1].split("\t"), lines[2].split("\t")
    header = dict(zip(keys, values, strict=True))
    labels = [c for c in lines[3].split("\t")[2:] if c]
    m = int(header["NumMarkers"])
    assert lines[4].split("\t")[2:5] == ["X1", "Y1", "Z1"]
    rows = [r.split("\t") for r in lines[6:] if r]
    assert all(len(r) == 2 + 3 * m for r in rows)
    data = np.array([[_num(c) for c in r] for r in rows])
    return {"header": header, "labels": labels, "frame": data[:, 0].astype(int),
            "time_s": data[:, 1], "points": data[:, 2:].reshape(len(rows), m, 3),
            "path_line": lines[0].split("\t")}


def read_mot(path: Path) -> dict:
    """An OpenSim .mot: header key=values, column names, data (N, K+1) with time first."""
    lines = Path(path).read_text().split("\n")
    end = lines.index("endheader")
    header = dict(line.split("=", 1) for line in lines[1:end] if "=" in line)
    columns = lines[end + 1].split("\t")
    data = np.array([[float(c) for c in r.split("\t")] for r in lines[end + 2:] if r])
    return {"name": lines[0], "header": header, "columns": columns, "data": data}
