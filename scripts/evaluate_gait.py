"""Gait parameters on the labelled Kinect TUG trials (``../shared/data/tug_kinect_dev``).

For every trial: the labelled walk-out and walk-back times (the labels' phases), then the
gait parameters (`analysis.gait`) of the walks as labelled and as `iaso tug` finds them:
steps (heel strikes, the ankle standing in for the heel the Kinect does not track),
cadence, gait speed, step length and double support; and the step count of the TUG metrics
(ankle-separation extremes) for comparison. A summary line gives the medians and how often
the labelled and detected walks agree on the step count. There is no ground truth for the
steps in these data: the figures are for plausibility (cadence 80-130 steps/min and
0.5-1.5 m/s are ordinary for these walkers).

Run: ``.venv/bin/python scripts/evaluate_gait.py [--data ../shared/data]``
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from analysis.gait import feet, gait_parameters  # noqa: E402
from analysis.segmentation import PHASE_CODE  # noqa: E402
from analysis.tug import analyse  # noqa: E402
from iaso.kinect import KINECT_UP_AXIS, load_kinect_trials  # noqa: E402

WALKS = ("walk_out", "walk_back")


def labelled_walks(labels: np.ndarray) -> dict[str, tuple[int, int]]:
    """Frames [first, last + 1) of each labelled walk."""
    out = {}
    for name in WALKS:
        idx = np.flatnonzero(labels == PHASE_CODE[name])
        if idx.size:
            out[name] = (int(idx[0]), int(idx[-1]) + 1)
    return out


def _fmt(v, spec: str) -> str:
    return format(v, spec) if v is not None else "-".rjust(len(format(0.0, spec)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data")
    args = parser.parse_args()
    trials = load_kinect_trials(args.data / "tug_kinect_dev" / "tug_kinect_dev.npz")
    print(f"{len(trials)} Kinect TUG trials at 30 fps; per walk: labelled time | labelled "
          "walk: steps, cadence (steps/min), speed (m/s), step length L/R (m), double "
          "support (%) | detected walk: steps, cadence | TUG ankle-separation steps")
    rows, same = [], 0
    for tr in trials:
        result = analyse(tr.points, KINECT_UP_AXIS, tr.fps, where=f"trial {tr.index}")
        sig = result.signals
        lab = gait_parameters(*feet(sig.floor_points_m), tr.fps, labelled_walks(tr.labels))
        det = result.metrics[0] if result.metrics else None
        for name in WALKS:
            g = lab.get(name)
            if g is None:
                continue
            lo, hi = labelled_walks(tr.labels)[name]
            d = det.gait.get(name, {}) if det else {}
            tug_steps = det.steps.get(name) if det else None
            same += int(d.get("steps") == g["steps"])
            rows.append((g["steps"], g.get("cadence_steps_per_min"), g.get("gait_speed_m_s")))
            left, right = g.get("left", {}), g.get("right", {})
            print(f"trial {tr.index:2d} {name:9s} {(hi - lo) / tr.fps:5.2f} s | "
                  f"{g['steps']:2d} steps, {_fmt(g.get('cadence_steps_per_min'), '5.1f')}, "
                  f"{_fmt(g.get('gait_speed_m_s'), '4.2f')} m/s, L "
                  f"{_fmt(left.get('step_length_m'), '4.2f')} R "
                  f"{_fmt(right.get('step_length_m'), '4.2f')} m, DS "
                  f"{_fmt(g.get('double_support_percent'), '4.1f')} | detected "
                  f"{d.get('steps', '-'):>2} steps, {_fmt(d.get('cadence_steps_per_min'), '5.1f')}"
                  f" | TUG {tug_steps if tug_steps is not None else '-'}")
    steps, cad, speed = (np.array([r[i] for r in rows if r[i] is not None], dtype=float)
                         for i in range(3))
    print(f"\n{len(rows)} labelled walks: median {np.median(steps):.0f} steps, cadence "
          f"{np.median(cad):.1f} steps/min (range {cad.min():.1f}-{cad.max():.1f}), speed "
          f"{np.median(speed):.2f} m/s (range {speed.min():.2f}-{speed.max():.2f}); "
          f"detected walks with the labelled walks' step count: {same}/{len(rows)}")


if __name__ == "__main__":
    main()
