"""Score the TUG analysis on the labelled Kinect trials (``../shared/data/tug_kinect_dev``)
and on the ways real recordings differ from them; fit the shipped model.

    .venv/bin/python scripts/evaluate_tug.py                  # every family, leave one trial out
    .venv/bin/python scripts/evaluate_tug.py --kfold 5        # 5-fold instead
    .venv/bin/python scripts/evaluate_tug.py --family unchanged --details
    .venv/bin/python scripts/evaluate_tug.py --in-sample      # the shipped model on all 35
    .venv/bin/python scripts/evaluate_tug.py --fit            # fit on all 35, write the model
    .venv/bin/python scripts/evaluate_tug.py --events         # how the events agree

Held out: in every fold a model (detector offsets, boundary voters, reference tempo) is
fitted on the unchanged training trials only (`analysis.training.fit_model`); the fold's
trials, changed by each family of `analysis.variations.FAMILIES` (sensor pitched and rolled
10 degrees, stops of 2 and 10 s before the turn, of 5 s mid-walk and in front of the chair,
a 3 s hold half way down and a 3 s freeze mid-turn, 0.5x, 0.25x (a 28-54 s TUG) and 2x
speed, the rise, the sitting down or the turn alone 0.4x as fast and the walks 0.5x, 60 and
15 fps, a person 0.8x and 1.2x the size, 2 cm joint noise, 2 cm of noise that wanders over
0.3 s (as a pose model's landmarks do), left and right swapped 5 times for 0.3 s, 10 % of
frames dropped, 1 s untracked mid-walk out, mid-turn, mid-rise and mid-turn to sit, the
recording cut mid-rise, and
three combined: 0.5x speed with a 6 s stop before the turn and 1 cm of
noise, a 10 s stop in 2 cm of noise, and the issue's Parkinson's patient: 1/3x speed, a
6.5 s stop before the turn, 0.8 s of sitting before the rise, 1 cm of wandering noise,
60 fps, and that patient seen by a calibrated pair; and the camera families, one camera and
a calibrated pair), go through the whole
`analysis.tug.analyse` with ``+y`` (the Kinect's axis) as the up hint.

One row per family: frame accuracy over the rows (95 % bootstrap interval over trials),
trials not segmented into exactly one complete trial, mean |transition error|, and the
total time's error (median and max of |reported - labelled|). Transition errors of a
slowed trial grow with it; ``mean|e| x speed`` gives them in the trial's own time.

The labels' total times scatter by themselves (``--total-time``: a labeller's start and
seated conventions vary from trial to trial, by more than the targets). ``moved`` (median
and max) measures the analysis alone: how far each trial's total time moved, against its
labelled total, when the trial was changed (`analysis.heldout.total_change_s`; in the
trial's own time; not for a recording cut mid-rise, which has no labelled start).
"""

from __future__ import annotations

import argparse
import hashlib
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from analysis.events import BOUNDARIES  # noqa: E402
from analysis.heldout import (  # noqa: E402
    FamilyScore,
    fold_models,
    prepare_trials,
    score_family,
    total_change_s,
)
from analysis.model import SHIPPED_MODEL, TugModel  # noqa: E402
from analysis.training import fit_model  # noqa: E402
from analysis.variations import FAMILIES, SPEEDS, Labelled  # noqa: E402
from iaso.kinect import KINECT_UP_AXIS, load_kinect_trials  # noqa: E402

DEFAULT_DATA = ROOT.parent / "shared" / "data" / "tug_kinect_dev" / "tug_kinect_dev.npz"
FPS = 30.0


def table_header() -> str:
    return (f"{'family':<36} {'accuracy %':>10} {'95 % interval':>13} {'incompl.':>8} "
            f"{'mean|e| s':>9} {'x speed':>7} {'total |e| med':>13} {'max':>6} "
            f"{'moved med':>9} {'max':>6}")


def _med_max(v: np.ndarray) -> tuple[float, float]:
    v = np.abs(v[np.isfinite(v)])
    return (float(np.median(v)), float(v.max())) if len(v) else (float("nan"), float("nan"))


def table_row(fs: FamilyScore, unchanged: FamilyScore | None = None) -> str:
    s = fs.score
    lo, hi = s.accuracy_interval()
    e = s.abs_errors()
    mean_e = float(e.mean()) if len(e) else float("nan")
    med, mx = _med_max(np.asarray(fs.total_errors_s, float))
    moved = (_med_max(total_change_s(fs, unchanged, SPEEDS.get(fs.name, 1.0)))
             if unchanged is not None and fs.name != unchanged.name else (np.nan, np.nan))
    return (f"{fs.name:<36} {100 * s.frame_accuracy:10.2f} {100 * lo:6.2f}-{100 * hi:6.2f} "
            f"{fs.incomplete:8d} {mean_e:9.3f} {mean_e * SPEEDS.get(fs.name, 1.0):7.3f} "
            f"{med:13.3f} {mx:6.3f} "
            + (f"{moved[0]:9.3f} {moved[1]:6.3f}" if np.isfinite(moved[0])
               else f"{'-':>9} {'-':>6}"))


def details(fs: FamilyScore) -> None:
    s = fs.score
    print(f"== {fs.name}: {len(s.trial_frames)} trials, {s.frames} rows")
    for name, acc in s.phase_accuracy.items():
        print(f"  {name:<13} {100 * acc:6.2f} %  ({s.phase_frames[name]} rows)")
    print("  transition error (s):   mean|e|  max|e|  mean e   n")
    for name in BOUNDARIES:
        e = np.asarray(s.transition_errors_s[name])
        if len(e):
            print(f"  {name:<12} {np.abs(e).mean():15.3f} {np.abs(e).max():7.3f} "
                  f"{e.mean():+7.3f} {len(e):3d}")
    print(f"  missed transitions {s.missed}; tempo factor found: median "
          f"{np.median(fs.tempo):.2f}, range {min(fs.tempo):.2f}-{max(fs.tempo):.2f}")


def total_time_limits(recs: list[Labelled], trials, models, folds: int) -> None:
    """What limits the total time's agreement with the labels: the held-out errors of the
    start and seated boundaries, their correlation, and the best any pair of physical events
    does (each pair's offset fitted on the other trials)."""
    from analysis.evaluation import boundary_frames
    from analysis.events import DETECTORS, detect_events
    from analysis.features import compute_signals
    from analysis.segmentation import Params, find_bouts
    from analysis.training import canonical_trial
    from analysis.tug import UP, analyse

    errs, pairs = [], {}
    for i, (rec, tt) in enumerate(zip(recs, trials, strict=True)):
        model = models[i % folds]
        b = boundary_frames(rec.labels)
        res = analyse(rec.points, rec.time_s, KINECT_UP_AXIS, model, rec.name)
        got = res.segmentation.trials[0].boundaries
        errs.append(((got["start"] - b["start"]) / FPS, (got["seated"] - b["seated"]) / FPS))
        canon = canonical_trial(tt, model)
        sig = compute_signals(canon.points, UP, FPS)
        ev = detect_events(sig, find_bouts(sig, Params())[0])
        for a in DETECTORS["start"]:
            for z in DETECTORS["seated"]:
                if np.isfinite(ev.get(a, np.nan)) and np.isfinite(ev.get(z, np.nan)):
                    body = (canon.grid_of(int(ev[z])) - canon.grid_of(int(ev[a]))) / FPS
                    label = (b["seated"] - b["start"]) / FPS
                    pairs.setdefault((a, z), {})[i] = label - body
    e = np.array(errs)
    total = e[:, 1] - e[:, 0]
    print(f"held-out boundary errors (s): start sd {e[:, 0].std():.3f}, seated sd "
          f"{e[:, 1].std():.3f}, correlation {np.corrcoef(e.T)[0, 1]:+.2f}; total time "
          f"|error| median {np.median(np.abs(total)):.3f} s, max {np.abs(total).max():.3f} s")
    print("labelled total minus the time between two physical events (start event -> seated "
          "event), the offset fitted on the other trials:")
    rows = []
    for (a, z), d in pairs.items():
        idx = sorted(d)
        if len(idx) < len(recs) - 2:
            continue
        vals = np.array([d[k] for k in idx])
        held = np.array([vals[j] - np.median(np.delete(vals, j)) for j in range(len(vals))])
        rows.append((float(np.median(np.abs(held))), float(np.abs(held).max()), a, z))
    for med, mx, a, z in sorted(rows)[:5]:
        print(f"  {a:>16} -> {z:<15} |error| median {med:.3f} s, max {mx:.3f} s")


def event_limits(trials, models, folds: int) -> None:
    """How each boundary's events agree with the labels and with each other, held out
    (`analysis.evaluation.event_agreement`), on the trials in the terms of their fold's
    model, before the votes."""
    from analysis.evaluation import boundary_frames, event_agreement
    from analysis.events import BOUNDARIES, DETECTORS, detect_events
    from analysis.segmentation import Params, find_bouts
    from analysis.training import canonical_signals

    res: dict[str, dict[str, list[float]]] = {b: {d: [] for d in DETECTORS[b]}
                                              for b in BOUNDARIES}
    for i, tt in enumerate(trials):
        _, sig, lab = canonical_signals(tt, models[i % folds])
        bouts = find_bouts(sig, Params())
        ev = detect_events(sig, bouts[0]) if bouts else {}
        truth = boundary_frames(lab)
        for b in BOUNDARIES:
            for d in DETECTORS[b]:
                res[b][d].append((truth.get(b, np.nan) - ev.get(d, np.nan)) / sig.fps)
    print("events before the votes, each shifted by the median offset of the other trials: "
          "mean |error| (s), trials fired; their errors' correlation; the mean and median "
          "of a boundary's shifted events")
    for b in BOUNDARIES:
        a = event_agreement(res[b])
        print(f"{b}: mean of events {a.combined_s['mean']:.3f} s, median "
              f"{a.combined_s['median']:.3f} s")
        for k, d in enumerate(a.detectors):
            corr = " ".join(f"{c:+.2f}" for c in a.correlation[k])
            print(f"  {d:<24} {a.held_out_s[k]:.3f} s  {a.fired[k]:3d}   {corr}")


def data_description(path: Path, n: int) -> dict[str, object]:
    return {"data": path.name, "sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
            "labels": "TST-TUG phases (0 sitting, 1 sit-to-stand, 2 walk out, 3 turn, "
                      "4 walk back, 5 turn and sit down)",
            "sensor": "Kinect v2, up hint +y", "trials": n}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA)
    ap.add_argument("--kfold", type=int, metavar="K",
                    help="K-fold cross-validation by trial (default: leave one trial out)")
    ap.add_argument("--family", action="append", choices=list(FAMILIES), metavar="NAME",
                    help="score only this family (repeatable); default all")
    ap.add_argument("--details", action="store_true",
                    help="per-phase accuracy and per-boundary errors of each family")
    ap.add_argument("--in-sample", action="store_true",
                    help="score the shipped model on every trial (in-sample, for reference)")
    ap.add_argument("--total-time", action="store_true",
                    help="what limits the total time's agreement with the labels (held out)")
    ap.add_argument("--events", action="store_true",
                    help="how each boundary's events agree with the labels and with each "
                         "other (held out, before the votes)")
    ap.add_argument("--fit", nargs="?", const=SHIPPED_MODEL, type=Path, metavar="FILE",
                    help=f"fit on every trial and write the model (default {SHIPPED_MODEL})")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    kinect = load_kinect_trials(args.data)
    recs = [Labelled.regular(t.points, t.labels, t.fps, f"trial {t.index}") for t in kinect]
    trials = prepare_trials(recs, FPS, KINECT_UP_AXIS)
    if args.fit:
        model = fit_model(trials, FPS, fitted_on=data_description(args.data, len(recs)))
        model.save(args.fit)
        print(f"wrote {args.fit}: {len(model.offsets_s)} detector offsets, voters for "
              f"{', '.join(model.voters)}, reference tempo {model.tempo_reference_s}")
        return 0
    if args.in_sample:
        folds, models = 1, [TugModel.load(SHIPPED_MODEL)]
        title = f"shipped model {SHIPPED_MODEL.name}, in-sample (fitted on these trials)"
    else:
        folds = args.kfold or len(recs)
        models = fold_models(trials, folds, FPS)
        title = ("leave one trial out" if folds == len(recs) else f"{folds}-fold") + \
            ", every model fitted on the unchanged training trials only"
    print(f"{len(recs)} labelled trials; {title}")
    if args.total_time:
        total_time_limits(recs, trials, models, folds)
        return 0
    if args.events:
        event_limits(trials, models, folds)
        return 0
    print(table_header())
    unchanged = None
    names = args.family or list(FAMILIES)
    if "unchanged" not in names:  # the reference of the "moved" columns
        unchanged = score_family("unchanged", FAMILIES["unchanged"], recs, models, folds,
                                 KINECT_UP_AXIS)
    for name in names:
        fs = score_family(name, FAMILIES[name], recs, models, folds, KINECT_UP_AXIS)
        unchanged = fs if name == "unchanged" else unchanged
        print(table_row(fs, unchanged), flush=True)
        if args.details:
            details(fs)
    print(f"({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
