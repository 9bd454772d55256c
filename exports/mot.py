"""OpenSim Storage (``.mot``) of the joint angles (``iaso export mot``).

Layout (OpenSim's ``Storage`` and ``STOFileAdapter`` read it; the GUI plots it)::

    NAME
    version=3
    nRows=N
    nColumns=K+1
    inDegrees=yes
    DataType=double
    endheader
    time  trunk_flexion  ...
    2.000000  4.21  ...

The columns are `kinematics.angles`' angles under their own names without ``_deg``
(degrees, ``inDegrees=yes``; definitions in ``docs/angles.md``), not the coordinates of an
OpenSim model: those come from fitting a model to the exported TRC. An undefined angle is
``nan``, as OpenSim writes and reads it. The header is the one OpenSim 4's ``STOFileAdapter``
writes (``version=3``, ``DataType=double``): with ``version=1`` OpenSim 4.6's ``Storage``
drops a final row that holds a NaN (checked with the ``opensim`` wheel).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from exports.atomic import atomic_path


def write_mot(path: str | os.PathLike[str], time_s: npt.ArrayLike, values: npt.ArrayLike,
              columns: Sequence[str], *, name: str = "joint angles") -> Path:
    """Write a table of angles (degrees) as an OpenSim ``.mot`` (aside, then renamed).

    Parameters
    ----------
    time_s : array of shape (N,)
    values : array of shape (N, K)
        NaN where undefined.
    columns : sequence of K str
        Column names (no whitespace).
    name : str
        The first header line.

    Raises `iaso.errors.RecordingError` when the file cannot be written.
    """
    t = np.asarray(time_s, dtype=np.float64)
    v = np.asarray(values, dtype=np.float64)
    if v.shape != (t.size, len(columns)):
        raise ValueError(f"values of shape ({t.size}, {len(columns)}) expected, got {v.shape}")
    lines = [name, "version=3", f"nRows={t.size}", f"nColumns={len(columns) + 1}",
             "inDegrees=yes", "DataType=double", "endheader", "\t".join(["time", *columns])]
    with atomic_path(path) as tmp, open(tmp, "w", encoding="ascii", newline="\n") as fh:
        fh.write("\n".join(lines) + "\n")
        line = "\t".join(["%.6f", *["%.4f"] * len(columns)]) + "\n"  # NaN -> "nan"
        fh.writelines(line % tuple(r) for r in np.column_stack([t, v]))
    return Path(path)
