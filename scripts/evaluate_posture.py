"""Print the thesis' tables for the posture classifier on the real labelled recordings.

* Kinect TUG trials (35, 30 fps): leave-one-trial-out, each trial scored by a model fitted on
  the shipped sample table without that trial's rows.
* Office sit/stand video (187 frames, 20 fps, single camera, MediaPipe world landmarks):
  scored by a model fitted on the Kinect rows only (no office frame in training).

Both in offline and live mode. Usage::

    GLOG_minloglevel=2 .venv/bin/python scripts/evaluate_posture.py [--data ../shared/data]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from classifier.datasets import Recording, kinect_recordings, office_recording
from classifier.evaluation import Evaluation, combine, evaluate, format_report
from classifier.labelling import label_recording
from classifier.model import default_samples, train

ROOT = Path(__file__).resolve().parents[1]


def score(rec: Recording, exclude: set[str], offline: bool) -> Evaluation:
    samples = default_samples()
    model = train(samples.subset(~np.isin(samples.recording, list(exclude))))
    labels, _ = label_recording(rec.points, rec.t_s, rec.up_axis, model, offline=offline)
    return evaluate(rec.truth, labels, rec.fps)


def run(data: Path) -> dict[str, Evaluation]:
    """Evaluations keyed ``"<dataset> <mode>"``."""
    kinect = kinect_recordings(data)
    office = office_recording(data)
    out = {}
    for mode, offline in (("offline", True), ("live", False)):
        out[f"kinect {mode}"] = combine([score(r, {r.name}, offline) for r in kinect])
        out[f"office {mode}"] = score(office, {"office"}, offline)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data")
    args = ap.parse_args()
    titles = {
        "kinect": "Kinect TUG, 35 trials, leave-one-trial-out",
        "office": "office video, single camera, model without office samples",
    }
    for key, ev in run(args.data).items():
        name, mode = key.split()
        print(format_report(ev, f"== {titles[name]} ({mode}) =="), end="\n\n")


if __name__ == "__main__":
    main()
