"""Score the TUG segmentation on the labelled Kinect trials (``../shared/data/tug_kinect_dev``).

    .venv/bin/python scripts/evaluate_tug.py                 # all 35 trials, shipped offsets
    .venv/bin/python scripts/evaluate_tug.py --split odd     # the held-out half
    .venv/bin/python scripts/evaluate_tug.py --tune          # re-tune offsets on the even
                                                             # trials, score the odd ones

Prints frame accuracy (overall and per phase), per-transition timing error (mean |error|,
max |error|, mean signed) and how many trials were segmented completely. A ``pause`` is
scored as the walk it interrupts (see `analysis.evaluation.map_for_scoring`).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from analysis.evaluation import Score, score, tune_offsets  # noqa: E402
from analysis.events import BOUNDARIES, DETECTORS, detect_events  # noqa: E402
from analysis.features import compute_signals  # noqa: E402
from analysis.segmentation import Params, find_bouts, segment  # noqa: E402
from iaso.kinect import KINECT_UP_AXIS, load_kinect_trials  # noqa: E402

DEFAULT_DATA = ROOT.parent / "shared" / "data" / "tug_kinect_dev" / "tug_kinect_dev.npz"


def report(title: str, s: Score, complete: int, total: int) -> None:
    print(f"== {title}: {total} trials, {s.frames} frames")
    print(f"frame accuracy over the 6 labels: {100 * s.frame_accuracy:.2f} %")
    for name, acc in s.phase_accuracy.items():
        print(f"  {name:<13} {100 * acc:6.2f} %  ({s.phase_frames[name]} frames)")
    print("transition timing error (s):      mean|e|  max|e|  mean e   n")
    for name in BOUNDARIES:
        e = np.asarray(s.transition_errors_s[name])
        if len(e):
            print(f"  {name:<12} {np.abs(e).mean():22.3f} {np.abs(e).max():7.3f} "
                  f"{e.mean():+7.3f} {len(e):3d}")
    a = s.abs_errors()
    print(f"  all transitions: mean |e| {a.mean():.3f} s, max |e| {a.max():.3f} s, "
          f"missed {s.missed}")
    print(f"trials segmented completely: {complete}/{total}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA)
    ap.add_argument("--split", choices=("all", "even", "odd"), default="all")
    ap.add_argument("--tune", action="store_true",
                    help="tune the detector offsets on the even trials and score the odd ones")
    args = ap.parse_args(argv)
    trials = load_kinect_trials(args.data)
    sigs = [compute_signals(t.points, KINECT_UP_AXIS, t.fps, f"trial {t.index}") for t in trials]
    params = Params()
    split = args.split
    if args.tune:
        base = Params(offsets_s={})
        tune = [i for i in range(len(trials)) if i % 2 == 0]
        events = []
        for i in tune:
            bouts = find_bouts(sigs[i], base)
            events.append(detect_events(sigs[i], bouts[0], base.thresholds) if bouts else {})
        offsets = tune_offsets(events, [trials[i].labels for i in tune], DETECTORS,
                               trials[0].fps)
        print("tuned offsets (s) on the even trials:")
        print("{\n" + "".join(f'    "{k}": {v},\n' for k, v in offsets.items()) + "}")
        params = replace(base, offsets_s=offsets)
        split = "odd"
    idx = [i for i in range(len(trials))
           if split == "all" or (i % 2 == 0) == (split == "even")]
    preds, complete = [], 0
    for i in idx:
        seg = segment(sigs[i], params)
        preds.append(seg.codes)
        complete += int(len(seg.trials) == 1 and seg.trials[0].complete)
    s = score(preds, [trials[i].labels for i in idx], trials[0].fps)
    report(f"{split} trials", s, complete, len(idx))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
