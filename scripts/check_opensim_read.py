"""Open an exported TRC and .mot with OpenSim's own readers and compare with the text.

OpenSim's Python wheel (``pip install opensim``, x86-64, Python 3.11) needs numpy >= 2.1, and
the project pins numpy < 2, so this runs in a separate environment and imports nothing of
the project::

    python3.11 -m venv /tmp/osim && /tmp/osim/bin/pip install opensim
    .venv/bin/iaso export trc SESSION --out take.trc
    .venv/bin/iaso export mot SESSION --out take.mot
    /tmp/osim/bin/python scripts/check_opensim_read.py take.trc take.mot

It prints what OpenSim read (rows, markers, rate, units, columns) and the largest
difference between OpenSim's numbers and a plain parse of the same text (0 when both read
the same values; NaN where both have NaN counts as equal).
"""

from __future__ import annotations

import sys

import numpy as np


def _lines(path: str) -> list[str]:
    with open(path) as fh:
        return fh.read().split("\n")


def _plain(path: str, skip: int) -> np.ndarray:
    rows = [r.split("\t") for r in _lines(path)[skip:] if r.strip()]
    return np.array([[float(c) for c in r if c != ""] for r in rows])


def _table(t, width: int) -> np.ndarray:
    return np.array([[t.getRowAtIndex(i)[j] for j in range(width)] for i in range(t.getNumRows())])


def _worst(a: np.ndarray, b: np.ndarray) -> float:
    same_nan = np.isnan(a) & np.isnan(b)
    if (np.isnan(a) != np.isnan(b)).any():
        return float("inf")
    return float(np.max(np.abs(np.where(same_nan, 0.0, a - b)))) if a.size else 0.0


def main(trc: str, mot: str) -> None:
    import opensim as osim

    print(f"OpenSim {osim.GetVersion()}")
    markers = osim.TimeSeriesTableVec3(trc)
    flat = markers.flatten()
    values = _table(flat, flat.getNumColumns())
    times = np.array(list(markers.getIndependentColumn()))
    text = _plain(trc, 6)
    print(f"{trc}: {markers.getNumRows()} rows, {markers.getNumColumns()} markers, DataRate "
          f"{markers.getTableMetaDataAsString('DataRate')}, Units "
          f"{markers.getTableMetaDataAsString('Units')}; largest difference from the text: "
          f"time {_worst(times, text[:, 1]):.3g} s, markers {_worst(values, text[:, 2:]):.3g}")
    angles = osim.TimeSeriesTable(mot)
    storage = osim.Storage(mot)
    body = _plain(mot, _lines(mot).index("endheader") + 2)
    got = np.column_stack([list(angles.getIndependentColumn()),
                           _table(angles, angles.getNumColumns())])
    print(f"{mot}: TimeSeriesTable {angles.getNumRows()} rows x {angles.getNumColumns()} "
          f"columns, inDegrees {angles.getTableMetaDataAsString('inDegrees')}; Storage "
          f"{storage.getSize()} rows, in degrees {storage.isInDegrees()}; largest difference "
          f"from the text: {_worst(got, body):.3g}")


if __name__ == "__main__":
    main(*sys.argv[1:3])
