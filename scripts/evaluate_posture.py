"""Print the thesis' tables for the posture classifier on the real labelled recordings.

* Kinect TUG trials (35, 30 fps): leave-one-trial-out; each trial scored by a model fitted
  on the shipped sample table without that trial's rows.
* Office sit/stand video (187 frames, 20 fps, one camera, MediaPipe world landmarks through
  the capture pipeline's pose estimator), two protocols:
  - Kinect only: the model has no office frame at all (train on the Kinect rows);
  - leave-transition-out: the video cut into one piece per labelled transition, each scored
    by a model without the office rows of that transition's neighbouring segments.

Each in offline and live mode. Delays are given twice: from the middle of the labelled
transition (the issue's measure) and from the middle of the body's vertical movement inside
it (the pelvis height's halfway crossing, `classifier.movement.pelvis_middles`), since the
Kinect labels put their transitions earlier than the body's movement.

``--pose-model heavy`` gives the office video's landmarks by MediaPipe's heavy model; it is
then scored by the Kinect-only model alone (the shipped office rows are the full model's).
Usage::

    GLOG_minloglevel=2 .venv/bin/python scripts/evaluate_posture.py [--data ../shared/data]
        [--pose-model full|heavy]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from capture.pose import PoseSettings, estimate_video
from capture.pose_models import DEFAULT_MODEL, MODELS
from classifier.crossval import (
    body_middles,
    leave_one_recording_out_labels,
    leave_transition_out,
    score,
)
from classifier.datasets import kinect_recordings, office_recording, office_video
from classifier.evaluation import Evaluation, combine, evaluate, format_report
from classifier.model import default_samples
from iaso.paths import SHARED_DATA


def run(data: Path, pose_model: str = DEFAULT_MODEL) -> dict[str, tuple[Evaluation, Evaluation]]:
    """(delays from the labelled middle, delays from the movement middle), keyed by a title."""
    samples = default_samples()
    kinect = kinect_recordings(data)
    office = office_recording(data, estimate_video(office_video(data),
                                                   PoseSettings(model=pose_model)))
    kinect_rows = samples.subset(samples.recording != office.name)
    out = {}
    for mode, offline in (("offline", True), ("live", False)):
        labels = leave_one_recording_out_labels(kinect, samples, offline=offline)
        out[f"Kinect TUG, 35 trials, leave-one-trial-out ({mode})"] = tuple(combine([
            evaluate(r.truth, lab, r.fps, body_middles(r) if b else None)
            for r, lab in zip(kinect, labels, strict=True)]) for b in (False, True))
        out[f"office video, single camera, {pose_model} pose model, model from Kinect trials "
            f"only ({mode})"] = tuple(
            score(office, kinect_rows, offline=offline, body=b) for b in (False, True))
        if pose_model != DEFAULT_MODEL:
            continue
        out[f"office video, single camera, leave-transition-out ({mode})"] = tuple(
            leave_transition_out(office, samples, offline=offline, body=b)
            for b in (False, True))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=SHARED_DATA)
    ap.add_argument("--pose-model", choices=tuple(MODELS), default=DEFAULT_MODEL,
                    help="MediaPipe landmark model for the office video (default full)")
    args = ap.parse_args()
    results = run(args.data, args.pose_model)
    for title, (ev, body) in sorted(results.items(), key=lambda kv: "live" in kv[0]):
        print(format_report(ev, f"== {title} =="))
        rows = format_report(body).splitlines()[4:-1]
        print("delays from the middle of the pelvis movement inside each labelled transition:")
        print("\n".join(rows), end="\n\n")


if __name__ == "__main__":
    main()
