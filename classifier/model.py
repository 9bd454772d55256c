"""Posture model files and the training-sample table.

A model file is JSON: the training table (features + labels) and the k-NN parameters,
tagged with a format name and version. Loading refits the k-NN (it only stores the samples),
so nothing executable is ever read from disk. The shipped default model is the sample table
``classifier/data/posture_samples.csv`` (rebuilt by ``scripts/build_posture_samples.py``).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from classifier.evidence import posture_evidence
from classifier.features import FEATURE_NAMES
from classifier.neighbours import CLASSES, Neighbours
from iaso.errors import InputFileError, RecordingError
from iaso.privacy import output_file

if TYPE_CHECKING:  # the estimator imports scikit-learn, which a live take never needs
    from classifier.knn import PostureKNN

MODEL_FORMAT = "iaso-posture-model"
MODEL_VERSION = 2
SAMPLE_META = ("recording", "frame", "label")
DEFAULT_SAMPLES = "posture_samples.csv"


@dataclass
class SampleTable:
    """Labelled feature rows: ``features`` (n, 6) as `FEATURE_NAMES`, ``labels`` (n,)
    sitting|standing, ``recording`` (n,) the recording each row came from (for grouped
    cross-validation), ``frame`` (n,) its frame there."""

    recording: npt.NDArray[np.str_]
    frame: npt.NDArray[np.int64]
    labels: npt.NDArray[np.str_]
    features: npt.NDArray[np.float64]

    def __len__(self) -> int:
        return int(self.labels.shape[0])

    def subset(self, mask: npt.NDArray[np.bool_]) -> SampleTable:
        return SampleTable(self.recording[mask], self.frame[mask], self.labels[mask],
                           self.features[mask])


def _cell(v: float) -> str:
    return "" if math.isnan(v) else f"{v:.4g}"


def write_samples(path: str | os.PathLike[str], table: SampleTable) -> None:
    """Write a sample table as CSV (``recording,frame,label,<features>``; empty = NaN)."""
    path = Path(path)
    try:
        with output_file(path) as tmp, open(tmp, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow([*SAMPLE_META, *FEATURE_NAMES])
            for i in range(len(table)):
                w.writerow([table.recording[i], int(table.frame[i]), table.labels[i],
                            *(_cell(v) for v in table.features[i])])
    except OSError as err:
        raise RecordingError(f"{path}: cannot write ({err.strerror})") from err


def parse_samples(text: str, where: str) -> SampleTable:
    """Parse sample-table CSV text; ``where`` names the source in error messages."""
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        raise InputFileError(f"{where}: empty file, expected a posture sample table")
    header = [h.strip() for h in rows[0]]
    missing = [c for c in ("label", *FEATURE_NAMES) if c not in header]
    if missing:
        raise InputFileError(f"{where}: missing column(s) {', '.join(missing)}")
    body = [r for r in rows[1:] if r]
    col = {c: header.index(c) for c in header}
    feats = np.full((len(body), len(FEATURE_NAMES)), np.nan)
    for i, r in enumerate(body):
        for j, name in enumerate(FEATURE_NAMES):
            cell = r[col[name]].strip() if col[name] < len(r) else ""
            try:
                feats[i, j] = float(cell) if cell else np.nan
            except ValueError as err:
                raise InputFileError(
                    f"{where}: row {i + 2}, column {name}: expected a number, got {cell!r}"
                ) from err
    labels = np.array([r[col["label"]].strip() for r in body], dtype="<U8")
    bad = sorted(set(labels) - set(CLASSES))
    if bad:
        raise InputFileError(f"{where}: column label must be sitting or standing, got "
                             f"{', '.join(bad)}")
    rec = np.array([r[col["recording"]] if "recording" in col else "" for r in body])
    frame = np.array([int(r[col["frame"]]) if "frame" in col else i for i, r in enumerate(body)])
    return SampleTable(rec, frame.astype(np.int64), labels, feats)


def read_samples(path: str | os.PathLike[str]) -> SampleTable:
    """Read a sample table CSV (see `write_samples`)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise InputFileError(f"{path}: cannot read sample table ({err})") from err
    return parse_samples(text, str(path))


def default_samples() -> SampleTable:
    """The shipped sample table (real labelled recordings)."""
    ref = resources.files("classifier") / "data" / DEFAULT_SAMPLES
    return parse_samples(ref.read_text(encoding="utf-8"), f"classifier/data/{DEFAULT_SAMPLES}")


def edit_samples(samples: SampleTable, **params: Any) -> SampleTable:
    """Drop the rows the other recordings' neighbours disagree with (Wilson editing, grouped
    by recording).

    Skeleton trackers glitch (a Kinect leg folded up while the person walks); such rows
    carry the label of the phase, not of the pose, and would pull the k-NN boundary. Each
    recording's rows are classified by a model fitted on the other recordings only, so a
    recording cannot vouch for its own glitches. With a single recording nothing is dropped.
    """
    groups = np.unique(samples.recording)
    if groups.size < 2:
        return samples
    keep = np.ones(len(samples), dtype=bool)
    for g in groups:
        mine = samples.recording == g
        others = samples.subset(~mine)
        if not set(CLASSES) <= set(others.labels):
            continue
        model = Neighbours(**params).fit(others.features, others.labels)
        p = posture_evidence(model, samples.features[mine])[0]
        agree = np.where(samples.labels[mine] == CLASSES[1], p >= 0.5, p < 0.5)
        keep[np.flatnonzero(mine)[~agree & ~np.isnan(p)]] = False
    return samples.subset(keep)


def train(samples: SampleTable, *, edit: bool = True, **params: Any) -> PostureKNN:
    """Fit a `PostureKNN` (keyword parameters as its constructor's) on a sample table,
    after `edit_samples` unless ``edit`` is False."""
    from classifier.knn import PostureKNN

    samples = _training_rows(samples, edit, params)
    return PostureKNN(**params).fit(samples.features, samples.labels)


def default_model() -> PostureKNN:
    """The default classifier, fitted on the shipped sample table."""
    return train(default_samples())


def default_neighbours() -> Neighbours:
    """The default classifier as `default_model`, built without scikit-learn: what a live
    take labels with (the same answers, `classifier.neighbours`)."""
    samples = _training_rows(default_samples(), True, {})
    return Neighbours().fit(samples.features, samples.labels)


def _training_rows(samples: SampleTable, edit: bool, params: dict) -> SampleTable:
    if not set(CLASSES) <= set(samples.labels):
        raise InputFileError("sample table needs both sitting and standing rows")
    return edit_samples(samples, **params) if edit else samples


def save_model(path: str | os.PathLike[str], model: PostureKNN) -> None:
    """Write a fitted model as versioned JSON (parameters + training table)."""
    path = Path(path)
    X = model.samples_ * model.scale_ + model.mean_
    doc = {
        "format": MODEL_FORMAT, "version": MODEL_VERSION, "features": list(FEATURE_NAMES),
        "params": model.get_params(),
        "labels": [CLASSES[i] for i in model.labels_],
        "samples": [[None if math.isnan(v) else round(float(v), 6) for v in row] for row in X],
    }
    try:
        with output_file(path) as tmp:
            tmp.write_text(json.dumps(doc, separators=(",", ":")) + "\n", encoding="utf-8")
    except OSError as err:
        raise RecordingError(f"{path}: cannot write model ({err.strerror})") from err


def load_model(path: str | os.PathLike[str]) -> PostureKNN:
    """Read a model written by `save_model`.

    Raises
    ------
    InputFileError
        The file is missing, not JSON, of another format or version, or malformed.
    """
    path = Path(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as err:
        raise InputFileError(f"{path}: not a posture model (cannot read as JSON: {err})") from err
    if not isinstance(doc, dict) or doc.get("format") != MODEL_FORMAT:
        raise InputFileError(f"{path}: not a posture model (format must be {MODEL_FORMAT!r})")
    if doc.get("version") == 1 and isinstance(doc.get("params"), dict):
        _version_1_params(doc["params"], path)
    elif doc.get("version") != MODEL_VERSION:
        raise InputFileError(f"{path}: posture model version {doc.get('version')!r}, this "
                             f"iaso reads version {MODEL_VERSION}; retrain with "
                             "'iaso classify train'")
    if doc.get("features") != list(FEATURE_NAMES):
        raise InputFileError(f"{path}: features must be {', '.join(FEATURE_NAMES)}")
    try:
        X = np.array([[np.nan if v is None else float(v) for v in row] for row in doc["samples"]])
        y = np.array(doc["labels"], dtype=str)
        params = dict(doc["params"])
        if sorted(set(y)) != list(CLASSES):
            raise ValueError(f"labels must be both of {', '.join(CLASSES)}")
        from classifier.knn import PostureKNN

        return PostureKNN(**params).fit(X.reshape(len(y), len(FEATURE_NAMES)), y)
    except (KeyError, TypeError, ValueError) as err:
        raise InputFileError(f"{path}: malformed posture model ({err})") from err


def _version_1_params(params: dict, path: Path) -> None:
    """Version 1 files also stored when to abstain (``min_features``, ``required_feature``),
    now fixed in `classifier.evidence`: drop them when they are those values."""
    from classifier.evidence import MIN_FEATURES, REQUIRED_FEATURE

    for key, now in (("min_features", MIN_FEATURES), ("required_feature", REQUIRED_FEATURE)):
        if params.pop(key, now) != now:
            raise InputFileError(f"{path}: version 1 model with {key} other than {now}; "
                                 f"retrain it with 'iaso classify train'")
