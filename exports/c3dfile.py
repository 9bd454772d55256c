"""C3D markers (``iaso export c3d``), written with the pure-Python ``c3d`` library.

``c3d`` (numpy only) rather than ``ezc3d``: ezc3d has no aarch64 wheels on PyPI (checked for
Python 3.10-3.12), so it would not install on the robot's Jetsons.

The file holds the 33 landmarks as points (labels, ``POINT:RATE``, ``POINT:UNITS``, float
storage), no analog channels. A missing landmark has residual -1, the C3D mark of an
invalid sample; a present one residual 0 (the reprojection error is in pixels, not in the
file's length unit, so it is not passed off as a C3D residual). ``POINT:DESCRIPTIONS``
says which MediaPipe landmark each point is; ``MANUFACTURER`` names the software.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from exports.atomic import atomic_path
from iaso import __version__
from iaso.errors import UsageError

#: A C3D parameter array stores each dimension in one signed byte: a label (one row of the
#: POINT:LABELS character array) can be at most 127 characters.
MAX_LABEL = 127
#: POINT:LABELS holds at most 255 labels (more need LABELS2, which this writer does not do).
MAX_POINTS = 255


def check_labels(labels: Sequence[str]) -> None:
    """`UsageError` for labels C3D cannot hold: too long, too many, not ASCII, repeated."""
    for label in labels:
        if len(label) > MAX_LABEL:
            raise UsageError(f"C3D point label {label[:20]!r}... is {len(label)} characters; "
                             f"the format allows at most {MAX_LABEL}")
        if not label.isascii() or not label.strip():
            raise UsageError(f"C3D point label {label!r} must be non-empty ASCII")
    if len(labels) > MAX_POINTS:
        raise UsageError(f"{len(labels)} C3D points; this writer stores at most {MAX_POINTS}")
    if len(set(labels)) != len(labels):
        raise UsageError("C3D point labels must be unique")


def write_c3d(path: str | os.PathLike[str], points: npt.ArrayLike, labels: Sequence[str],
              rate_hz: float, units: str, *, descriptions: Sequence[str] | None = None,
              first_frame: int = 1) -> Path:
    """Write markers to a C3D file (aside, then renamed).

    Parameters
    ----------
    points : array of shape (N, M, 3)
        Positions in ``units`` (``"mm"`` or ``"m"``); NaN where missing.
    labels : sequence of M str
        Point labels (`check_labels`).
    rate_hz : float
    descriptions : sequence of M str, optional
    first_frame : int
        ``TRIAL:ACTUAL_START_FIELD`` (1-based).

    Raises `UsageError` for labels C3D cannot hold (before anything is written),
    `iaso.errors.RecordingError` when the file cannot be written.
    """
    import c3d

    p = np.asarray(points, dtype=np.float64)
    n, m = p.shape[:2]
    if p.shape != (n, len(labels), 3) or n == 0:
        raise ValueError(f"points (N > 0, {len(labels)}, 3) expected, got {p.shape}")
    check_labels(labels)
    writer = c3d.Writer(point_rate=float(rate_hz), analog_rate=0.0, point_scale=-1.0,
                        point_units=units.ljust(4))
    writer.set_point_labels(list(labels))
    writer.set_start_frame(first_frame)
    writer.set_screen_axis("+X", "+Z")
    if descriptions is not None:
        desc = [d[:MAX_LABEL] for d in descriptions]
        width = max(len(d) for d in desc)
        writer.point_group.add_str("DESCRIPTIONS", "Point descriptions.",
                                   "".join(d.ljust(width) for d in desc), width, len(desc))
    maker = writer.get_create("MANUFACTURER")
    for key, text in (("COMPANY", "iaso-mocap"), ("SOFTWARE", "iaso export c3d"),
                      ("VERSION_LABEL", __version__)):
        maker.add_str(key, "", text, len(text))
    cells = np.zeros((n, m, 5))
    ok = np.isfinite(p).all(axis=-1)
    cells[..., :3] = np.where(ok[..., None], p, 0.0)
    cells[..., 3] = np.where(ok, 0.0, -1.0)
    empty = np.zeros((0, 0))
    writer.add_frames([(cells[i], empty) for i in range(n)])
    with atomic_path(path) as tmp, open(tmp, "wb") as fh, warnings.catch_warnings():
        warnings.filterwarnings("ignore", "No analog data", UserWarning)
        writer.write(fh)
    return Path(path)
