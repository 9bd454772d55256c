"""``iaso tug``: Timed Up and Go analysis of a session folder or a pose3d.csv."""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import numpy as np

from iaso.errors import UsageError
from iaso.session import UP_AXES

log = logging.getLogger(__name__)


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "tug", help="Timed Up and Go: phases, metrics and report from a 3D pose recording",
        description="Segment each Timed Up and Go trial of a 3D pose recording into sitting, "
        "sit-to-stand, walk out, turn, walk back, turn-to-sit (and pauses), compute the "
        "clinical metrics and write tug.json, tug_phases.csv and report.html.")
    p.add_argument("input", help="session folder or pose3d.csv")
    p.add_argument("--up", choices=UP_AXES, metavar="AXIS",
                   help="up axis, one of %(choices)s (default: from session.json); a hint: "
                   "the vertical is found from the body and checked against it")
    p.add_argument("--fps", type=positive_finite, metavar="F",
                   help="frame rate of the rows (default: from the time_s column)")
    p.add_argument("--model", type=Path, metavar="FILE",
                   help="TUG model file (default: the shipped one, fitted on the 35 labelled "
                   "Kinect trials)")
    p.add_argument("--out", required=True, type=Path, help="output folder")
    p.add_argument("--pdf", action="store_true", help="also write report.pdf")
    p.set_defaults(func=run_tug)


def positive_finite(text: str) -> float:
    """Argument type: a finite number above 0."""
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not (np.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
    return v


def row_times(time_s: np.ndarray, n: int, fps: float | None, where: str) -> np.ndarray:
    """Time of each row: ``time_s`` when it increases, else row / ``fps``; `UsageError`
    when neither is usable."""
    t = np.asarray(time_s, dtype=float)
    if fps is not None:
        return np.arange(n) / fps + (float(t[0]) if len(t) and np.isfinite(t[0]) else 0.0)
    if t.shape == (n,) and np.isfinite(t).all() and np.all(np.diff(t) > 0):
        return t
    raise UsageError(f"{where}: column time_s does not increase from row to row, so it gives "
                     "no time line; pass --fps")


def run_tug(args: argparse.Namespace) -> int:
    from analysis.model import SHIPPED_MODEL, TugModel
    from analysis.output import result_dict, row_phases, write_outputs
    from analysis.report import write_report
    from analysis.tug import analyse
    from iaso.csvio import read_pose3d
    from iaso.session import resolve_pose3d
    from iaso.units import require_metres

    csv_path, info = resolve_pose3d(args.input)
    up = args.up or (info.up_axis if info else None)
    model_path = getattr(args, "model", None) or SHIPPED_MODEL
    model = TugModel.load(model_path)
    table = read_pose3d(csv_path)
    require_metres(table.points, str(csv_path))
    times = row_times(table.time_s, len(table), args.fps, str(csv_path))
    posture = table.extra.get("posture")
    result = analyse(table.points, times, up, model, str(csv_path), posture)
    for w in result.warnings:
        log.warning("%s", w)
    if up is None:
        log.info("%s: no up axis given (no session.json beside it, no --up); the vertical "
                 "found from the body is used", csv_path)
    data = result_dict(result, str(csv_path), table.frame, model, str(model_path))
    if info is not None:  # a single camera's distances are less certain (#16)
        from analysis.uncertainty import add_uncertainty, single_camera_uncertainty

        add_uncertainty(data, single_camera_uncertainty(info.quality.get("monocular")),
                        info.warnings)
    write_outputs(args.out, data, row_phases(result), table.frame, times)
    paths = write_report(args.out, data, result, pdf=args.pdf)
    for t in data["trials"]:
        m = t["metrics"]
        state = "complete" if t["complete"] else \
            "INCOMPLETE (" + "; ".join(t["incomplete_because"]) + ")"
        total = "n/a"
        if m["total_time_s"] is not None:
            total = ("at least " if m["total_time_at_least"] else "") + \
                f"{m['total_time_s']:.2f} s"
        log.info("trial %d: %s, total time %s", t["index"] + 1, state, total)
        for note in t["notes"]:
            log.info("trial %d: %s", t["index"] + 1, note)
    log.info("wrote %s, %s and %s", args.out / "tug.json", args.out / "tug_phases.csv",
             ", ".join(str(p) for p in paths))
    return 0
