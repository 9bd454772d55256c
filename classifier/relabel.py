"""Rewrite the posture columns of a ``pose3d.csv`` (any origin), leaving every other cell as
it was."""

from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np
import numpy.typing as npt

from classifier.evidence import REQUIRED_FEATURE
from classifier.features import FEATURE_NAMES, posture_features
from classifier.knn import PostureKNN
from classifier.labelling import label_recording
from iaso.csvio import read_pose3d
from iaso.errors import InputFileError, RecordingError
from iaso.privacy import output_file
from iaso.progress import Report
from iaso.units import require_metres

POSTURE_COLUMNS = ("posture", "posture_confidence")
#: Features without which no frame can be classified (see `classifier.evidence`).
_NEEDED = "left or right hip and knee (and preferably ankle and shoulder)"


def classify_csv(
    csv_path: str | os.PathLike[str], up_axis: str, model: PostureKNN, *, offline: bool,
    out: str | os.PathLike[str] | None = None, progress: Report | None = None,
) -> tuple[npt.NDArray[np.str_], npt.NDArray[np.float64]]:
    """Label every frame of a ``pose3d.csv`` and write ``posture``/``posture_confidence``
    (``progress``: `classifier.labelling.label_recording`'s).

    Parameters
    ----------
    csv_path : path
        The ``pose3d.csv`` to label (any landmark subset).
    up_axis : str
        Up axis of its coordinates.
    model : PostureKNN
    offline : bool
        Offline (non-causal) or live (causal) labelling.
    out : path or None
        Where to write; None rewrites ``csv_path`` in place (atomically).

    Returns
    -------
    labels : ndarray of shape (N,), str
    confidence : ndarray of shape (N,)
    """
    path = Path(csv_path)
    table = read_pose3d(path)
    require_metres(table.points, str(path))
    feats = posture_features(table.points, up_axis)
    if len(table) and np.isnan(feats[:, REQUIRED_FEATURE]).all():
        raise InputFileError(f"{path}: no frame has the landmarks posture needs ({_NEEDED})")
    if len(table) and np.isnan(feats).all():
        raise InputFileError(f"{path}: no frame has any of the features "
                             f"{', '.join(FEATURE_NAMES)}")
    t = table.time_s
    if np.isnan(t).any() or (np.diff(t) < 0).any():
        raise InputFileError(f"{path}: column time_s must be filled and non-decreasing")
    labels, conf = label_recording(table.points, t, up_axis, model, offline=offline,
                                   progress=progress)
    _write_columns(path, Path(out) if out is not None else path, labels, conf)
    return labels, conf


def _write_columns(src: Path, dst: Path, labels: npt.NDArray[np.str_],
                   conf: npt.NDArray[np.float64]) -> None:
    """Copy ``src`` to ``dst`` (atomically, through `iaso.privacy.output_file`) row by row,
    with the posture columns (appended if absent) set from ``labels`` and ``conf``; every
    other cell as it was. One row is held at a time: a long recording's cells as Python
    strings (~60 B each, 235 a row) would cost more than its arrays."""
    try:
        fin = open(src, encoding="utf-8")  # noqa: SIM115 - closed by the with below
    except OSError as err:
        raise InputFileError(f"{src}: cannot read ({err.strerror})") from err
    try:
        with fin, output_file(dst) as tmp, open(tmp, "w", newline="", encoding="utf-8") as fh:
            rows = csv.reader(fin)
            header = next(rows)
            cols = []
            for name in POSTURE_COLUMNS:
                if name not in header:
                    header.append(name)
                cols.append(header.index(name))
            out = csv.writer(fh, lineterminator="\n")
            out.writerow(header)
            i = 0
            for row in rows:
                if not row:
                    continue
                row.extend([""] * (len(header) - len(row)))
                if i < len(labels):  # a final row cut short by a crash is not in the table
                    row[cols[0]] = str(labels[i])
                    row[cols[1]] = f"{conf[i]:.3f}"
                out.writerow(row)
                i += 1
    except OSError as err:
        raise RecordingError(f"{dst}: cannot write ({err.strerror})") from err
