"""Rebuild classifier/data/posture_samples.csv, the default posture model's training table.

Sources (../shared/data, not shipped): the office sit/stand video (MediaPipe Pose world
landmarks, model_complexity=1, up axis -y; frames labelled sitting/standing in labels.csv)
and the 35 Kinect TUG trials (phase 0 sitting, 2-4 standing; every ``--kinect-step``-th
frame). Transition frames are left out. Usage::

    GLOG_minloglevel=2 .venv/bin/python scripts/build_posture_samples.py
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from capture.pose import estimate_video
from classifier.datasets import Recording, kinect_recordings, office_recording, office_video
from classifier.features import posture_features
from classifier.model import DEFAULT_SAMPLES, SampleTable, write_samples
from iaso.paths import SHARED_DATA

ROOT = Path(__file__).resolve().parents[1]


def samples_of(rec: Recording, step: int = 1) -> SampleTable:
    """Sitting/standing frames of a recording as sample rows (every ``step``-th frame)."""
    feats = posture_features(rec.points, rec.up_axis)
    keep = np.isin(rec.truth, ("sitting", "standing"))
    keep &= np.arange(len(keep)) % step == 0
    keep &= ~np.isnan(feats).all(axis=1)
    frames = np.flatnonzero(keep)
    return SampleTable(np.full(frames.size, rec.name), frames.astype(np.int64),
                       rec.truth[keep].astype("<U8"), feats[keep])


def concat(tables: list[SampleTable]) -> SampleTable:
    return SampleTable(*(np.concatenate([getattr(t, k) for t in tables])
                         for k in ("recording", "frame", "labels", "features")))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=SHARED_DATA)
    ap.add_argument("--out", type=Path, default=ROOT / "classifier" / "data" / DEFAULT_SAMPLES)
    ap.add_argument("--kinect-step", type=int, default=3)
    args = ap.parse_args()
    tables = [samples_of(office_recording(args.data, estimate_video(office_video(args.data))))]
    tables += [samples_of(r, args.kinect_step) for r in kinect_recordings(args.data)]
    table = concat(tables)
    write_samples(args.out, table)
    n_sit = int(np.sum(table.labels == "sitting"))
    print(f"{args.out}: {len(table)} samples ({n_sit} sitting, {len(table) - n_sit} standing) "
          f"from {len(tables)} recordings")


if __name__ == "__main__":
    main()
