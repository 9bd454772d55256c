"""TRC, the marker text format OpenSim and Pose2Sim read (``iaso export trc``).

Layout (tab-separated; OpenSim's ``TRCFileAdapter`` and Pose2Sim read it)::

    PathFileType  4  (X/Y/Z)  NAME.trc
    DataRate  CameraRate  NumFrames  NumMarkers  Units  OrigDataRate  OrigDataStartFrame
        OrigNumFrames                              (one line in the file)
    60.00     60.00       N          33          mm     60.00         1     N
    Frame#  Time  nose        left_eye_inner  ...
                  X1  Y1  Z1  X2  Y2  Z2      ...
    <blank line>
    1       2.000000  ...

Frames are numbered from 1; ``Time`` is the session time (s). A missing landmark is
``nan``, as OpenSim's TRCFileAdapter writes and reads it (it refuses empty cells at the
end of a row), so OpenSim leaves that marker out of inverse kinematics in that frame.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from exports.atomic import atomic_path

FloatArray = npt.NDArray[np.float64]


def write_trc(path: str | os.PathLike[str], points: npt.ArrayLike, labels: Sequence[str],
              time_s: npt.ArrayLike, rate_hz: float, units: str) -> Path:
    """Write markers to a TRC file (aside, then renamed).

    Parameters
    ----------
    points : array of shape (N, M, 3)
        Marker positions in ``units``, in the axes wanted in the file; NaN where missing.
    labels : sequence of M str
        Marker names (no tabs).
    time_s : array of shape (N,)
    rate_hz : float
        ``DataRate`` and ``CameraRate``.
    units : str
        ``"mm"`` or ``"m"``, written in the header.

    Returns the path written. Raises `iaso.errors.RecordingError` when it cannot be written.
    """
    p = np.asarray(points, dtype=np.float64)
    t = np.asarray(time_s, dtype=np.float64)
    n, m = p.shape[:2]
    if p.shape != (n, len(labels), 3) or t.shape != (n,):
        raise ValueError(f"points (N, M, 3) with M = {len(labels)} labels and time_s (N,) "
                         f"expected, got {p.shape} and {t.shape}")
    path = Path(path)
    digits = 2 if units == "mm" else 5
    header = [
        f"PathFileType\t4\t(X/Y/Z)\t{path.name}",
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\t"
        "OrigDataStartFrame\tOrigNumFrames",
        f"{rate_hz:.2f}\t{rate_hz:.2f}\t{n}\t{m}\t{units}\t{rate_hz:.2f}\t1\t{n}",
        "Frame#\tTime\t" + "\t\t\t".join(labels) + "\t\t",
        "\t\t" + "\t".join(f"X{i}\tY{i}\tZ{i}" for i in range(1, m + 1)),
        "",
    ]
    rows = np.column_stack([np.arange(1, n + 1), t, p.reshape(n, 3 * m)])
    line = "\t".join(["%d", "%.6f", *[f"%.{digits}f"] * (3 * m)]) + "\n"  # NaN -> "nan"
    with atomic_path(path) as tmp, open(tmp, "w", encoding="ascii", newline="\n") as fh:
        fh.write("\n".join(header) + "\n")
        fh.writelines(line % tuple(r) for r in rows)
    return path
