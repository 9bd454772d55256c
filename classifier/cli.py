"""``iaso classify``: (re)label a recording, train a model, evaluate labels.

Forms::

    iaso classify SESSION_OR_POSE3D_CSV [--up AXIS] [--offline] [--model MODEL] [--out FILE]
    iaso classify train --samples CSV --out MODEL [--neighbors K]
    iaso classify evaluate PREDICTIONS --labels LABELS [--fps F]

The first positional argument is checked against ``train`` and ``evaluate``; anything else
is the recording to label.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from iaso.errors import UsageError
from iaso.session import UP_AXES

USAGE = """iaso classify SESSION_OR_POSE3D_CSV [--up AXIS] [--offline] [--model MODEL] [--out FILE]
       iaso classify train --samples CSV --out MODEL [--neighbors K]
       iaso classify evaluate PREDICTIONS --labels LABELS [--fps F]"""


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "classify", help="sitting/standing labels: relabel a recording, train, evaluate",
        usage=USAGE, description="(Re)label a recording with sitting/standing, train a "
        "posture model, or score labels against reference labels.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Run 'iaso classify train --help' or 'iaso classify evaluate --help' for theirs.\n"
               "Relabel options: --up AXIS (one of " + ", ".join(UP_AXES) + "; default: "
               "session.json), --offline (non-causal, no lag), --model MODEL (default: the "
               "shipped model), --out FILE (write a copy instead of rewriting in place).",
    )
    p.add_argument("target", metavar="SESSION_OR_POSE3D_CSV|train|evaluate")
    p.add_argument("rest", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)
    p.set_defaults(func=run)


class _Parser(argparse.ArgumentParser):
    """Inner parser: a bad flag is a `UsageError` (one line, exit 2 through ``iaso``)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise UsageError(f"{self.prog}: {message} (see '{self.prog} --help')")


def _parser(prog: str, description: str) -> argparse.ArgumentParser:
    return _Parser(prog=prog, description=description)


def _attach_values(argv: Sequence[str], flags: Sequence[str]) -> list[str]:
    """``--up -y`` -> ``--up=-y`` (argparse would take ``-y`` for an option)."""
    out, it = [], iter(argv)
    for a in it:
        if a in flags:
            out.append(f"{a}={next(it, '')}")
        else:
            out.append(a)
    return out


def run(args: argparse.Namespace) -> int:
    if args.target == "train":
        return _train(args.rest)
    if args.target == "evaluate":
        return _evaluate(args.rest)
    return _relabel(args.target, args.rest, args.quiet)


def _relabel(target: str, argv: Sequence[str], quiet: bool = False) -> int:
    p = _parser("iaso classify", "Label every frame of a session or pose3d.csv.")
    p.add_argument("--up", choices=UP_AXES, help="up axis (default: session.json)")
    p.add_argument("--offline", action="store_true", help="non-causal labels, no lag")
    p.add_argument("--model", help="model file from 'iaso classify train'")
    p.add_argument("--out", help="write a labelled copy here instead of in place")
    a = p.parse_args(_attach_values(argv, ("--up",)))
    from classifier.model import default_model, load_model
    from classifier.relabel import classify_csv
    from iaso.progress import for_command
    from iaso.session import resolve_pose3d

    csv_path, info = resolve_pose3d(target)
    up = a.up or (info.up_axis if info is not None else None)
    if up is None:
        raise UsageError(f"{csv_path}: no session.json beside it; give the up axis with --up")
    model = load_model(a.model) if a.model else default_model()
    with for_command(quiet) as bar:
        labels, _ = classify_csv(csv_path, up, model, offline=a.offline, out=a.out,
                                 progress=bar)
    n = {k: int((labels == k).sum()) for k in ("sitting", "standing", "unknown")}
    mode = "offline" if a.offline else "live"
    sys.stdout.write(f"{a.out or csv_path}: {len(labels)} frames labelled ({mode}, up {up}): "
                     f"{n['sitting']} sitting, {n['standing']} standing, "
                     f"{n['unknown']} unknown\n")
    return 0


def _train(argv: Sequence[str]) -> int:
    p = _parser("iaso classify train", "Fit a posture model on a labelled sample table.")
    p.add_argument("--samples", required=True,
                   help="CSV: label (sitting|standing), feature columns, optional recording")
    p.add_argument("--out", required=True, help="model file to write (JSON)")
    p.add_argument("--neighbors", type=int, default=9, help="k of the k-NN (default 9)")
    a = p.parse_args(argv)
    if a.neighbors < 1:
        raise UsageError(f"--neighbors must be at least 1, got {a.neighbors}")
    from classifier.model import read_samples, save_model, train

    samples = read_samples(a.samples)
    model = train(samples, n_neighbors=a.neighbors)
    save_model(a.out, model)
    sys.stdout.write(f"{a.out}: model from {len(model.labels_)} of {len(samples)} samples "
                     f"(k={a.neighbors})\n")
    return 0


def _evaluate(argv: Sequence[str]) -> int:
    p = _parser("iaso classify evaluate", "Score posture labels against reference labels.")
    p.add_argument("predictions", help="labelled pose3d.csv (frame, posture columns)")
    p.add_argument("--labels", required=True,
                   help="first_frame,last_frame,label or frame,label CSV")
    p.add_argument("--fps", type=float, help="frame rate (default: from time_s)")
    a = p.parse_args(argv)
    from classifier.evaluation import evaluate, format_report
    from classifier.labelfile import predictions_on_grid, read_predictions, read_reference_labels

    frames, pred, fps = predictions_on_grid(*read_predictions(a.predictions), a.fps,
                                            a.predictions)
    truth = read_reference_labels(a.labels)
    import numpy as np

    ref = np.array([truth.get(int(f), "") for f in frames], dtype="<U10")
    sys.stdout.write(format_report(evaluate(ref, pred, fps), f"{a.predictions} vs {a.labels} "
                                   f"({fps:.4g} fps)") + "\n")
    return 0
