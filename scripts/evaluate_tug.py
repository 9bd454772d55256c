"""Score the TUG segmentation on the labelled Kinect trials (``../shared/data/tug_kinect_dev``).

    .venv/bin/python scripts/evaluate_tug.py             # all 35 trials, shipped model (in-sample)
    .venv/bin/python scripts/evaluate_tug.py --kfold 5   # 5-fold cross-validation by trial
    .venv/bin/python scripts/evaluate_tug.py --kfold 35  # leave one trial out
    .venv/bin/python scripts/evaluate_tug.py --cv        # 2-fold (even/odd trials)
    .venv/bin/python scripts/evaluate_tug.py --tune all  # offsets to ship (tuned on all 35)
    .venv/bin/python scripts/evaluate_tug.py --fit       # voters and templates to ship (all
                                                         # 35), written to analysis/tug_*.json

In every cross-validation, everything learned (detector offsets, boundary voters, templates
and their weights, `analysis.training.fit_params`) is fitted on the training trials only.

Prints frame accuracy (overall, with a 95 % bootstrap interval over trials, and per phase),
per-transition timing error (mean |error|, max |error|, mean signed) and how many trials
were segmented completely. A ``pause`` is scored as the walk it interrupts (see
`analysis.evaluation.map_for_scoring`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from analysis.alignment import TEMPLATES_PATH, templates_to_json  # noqa: E402
from analysis.evaluation import Score, score  # noqa: E402
from analysis.events import BOUNDARIES  # noqa: E402
from analysis.features import compute_signals  # noqa: E402
from analysis.segmentation import Params, segment  # noqa: E402
from analysis.training import fit_params  # noqa: E402
from analysis.voting import VOTERS_PATH, voters_to_json  # noqa: E402
from iaso.kinect import KINECT_UP_AXIS, load_kinect_trials  # noqa: E402

DEFAULT_DATA = ROOT.parent / "shared" / "data" / "tug_kinect_dev" / "tug_kinect_dev.npz"


def report(title: str, s: Score, complete: int, total: int) -> None:
    print(f"== {title}: {total} trials, {s.frames} frames")
    lo, hi = s.accuracy_interval()
    print(f"frame accuracy over the 6 labels: {100 * s.frame_accuracy:.2f} %  "
          f"(95 % bootstrap interval over trials {100 * lo:.2f}-{100 * hi:.2f} %)")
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


def tuned_params(trials, sigs, idx: list[int]) -> Params:
    """Params with offsets, templates and weights fitted on the trials ``idx``."""
    return fit_params([sigs[i] for i in idx], [trials[i].labels for i in idx])


def cross_validate(trials, sigs, folds: list[list[int]], verbose: bool) -> None:
    preds, labels, complete = [], [], 0
    fps = trials[0].fps
    for k, test in enumerate(folds):
        train = [i for i in range(len(trials)) if i not in test]
        params = tuned_params(trials, sigs, train)
        p, c = predict(sigs, test, params)
        if verbose:
            weights = {b: t.weight for b, t in params.templates.items()}
            print(f"fold {k}: scored {test}, voters {sorted(params.voters)}, "
                  f"template weights {weights}")
        preds += p
        labels += [trials[i].labels for i in test]
        complete += c
    report(f"{len(folds)}-fold cross-validation by trial, all trials held out",
           score(preds, labels, fps), complete, len(trials))


def predict(sigs, idx: list[int], params: Params) -> tuple[list, int]:
    preds, complete = [], 0
    for i in idx:
        seg = segment(sigs[i], params)
        preds.append(seg.codes)
        complete += int(len(seg.trials) == 1 and seg.trials[0].complete)
    return preds, complete


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA)
    ap.add_argument("--split", choices=("all", "even", "odd"), default="all",
                    help="trials to score with the shipped offsets")
    ap.add_argument("--cv", action="store_true",
                    help="2-fold cross-validation: tune the offsets on the even trials and "
                    "score the odd ones, then the other way round; pooled held-out score")
    ap.add_argument("--kfold", type=int, metavar="K",
                    help="K-fold cross-validation by trial (trial i in fold i mod K; "
                    "K = number of trials is leave-one-trial-out)")
    ap.add_argument("--fit", action="store_true",
                    help="fit voters and templates on all trials and write them to "
                    f"{VOTERS_PATH.name} and {TEMPLATES_PATH.name}")
    ap.add_argument("--tune", choices=("all", "even", "odd"),
                    help="print the offsets tuned on these trials (to paste into "
                    "analysis/segmentation.py)")
    args = ap.parse_args(argv)
    trials = load_kinect_trials(args.data)
    sigs = [compute_signals(t.points, KINECT_UP_AXIS, t.fps, f"trial {t.index}") for t in trials]
    folds = {"all": list(range(len(trials))),
             "even": [i for i in range(len(trials)) if i % 2 == 0],
             "odd": [i for i in range(len(trials)) if i % 2 == 1]}
    fps = trials[0].fps
    if args.tune:
        offsets = tuned_params(trials, sigs, folds[args.tune]).offsets_s
        print(f"offsets (s) tuned on the {args.tune} trials:")
        print("{\n" + "".join(f'    "{k}": {v},\n' for k, v in offsets.items()) + "}")
        return 0
    if args.fit:
        params = tuned_params(trials, sigs, folds["all"])
        TEMPLATES_PATH.write_text(templates_to_json(params.templates) + "\n")
        VOTERS_PATH.write_text(voters_to_json(params.voters) + "\n")
        print(f"wrote {VOTERS_PATH}: {len(params.voters)} voters")
        print(f"wrote {TEMPLATES_PATH}: weights "
              f"{ {b: t.weight for b, t in params.templates.items()} }")
        return 0
    if args.kfold:
        k = args.kfold
        cross_validate(trials, sigs, [list(range(j, len(trials), k)) for j in range(k)],
                       verbose=True)
        return 0
    if args.cv:
        preds, labels, complete = [], [], 0
        for tune, test in (("even", "odd"), ("odd", "even")):
            params = tuned_params(trials, sigs, folds[tune])
            print(f"template weights fitted on {tune}: "
                  f"{ {b: t.weight for b, t in params.templates.items()} }")
            p, c = predict(sigs, folds[test], params)
            s = score(p, [trials[i].labels for i in folds[test]], fps)
            report(f"tuned on {tune}, scored on {test}", s, c, len(folds[test]))
            preds += p
            labels += [trials[i].labels for i in folds[test]]
            complete += c
        report("2-fold cross-validation, all trials held out", score(preds, labels, fps),
               complete, len(trials))
        return 0
    idx = folds[args.split]
    preds, complete = predict(sigs, idx, Params())
    s = score(preds, [trials[i].labels for i in idx], fps)
    report(f"{args.split} trials, shipped model (in-sample)", s, complete, len(idx))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
