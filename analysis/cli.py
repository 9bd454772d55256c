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
                   help="up axis, one of %(choices)s (default: from session.json)")
    p.add_argument("--fps", type=float, help="frame rate (default: from the time_s column)")
    p.add_argument("--out", required=True, type=Path, help="output folder")
    p.add_argument("--pdf", action="store_true", help="also write report.pdf")
    p.set_defaults(func=run_tug)


def fps_from_times(time_s: np.ndarray, where: str) -> float:
    """Frame rate from the median interval of ``time_s``; `UsageError` if it is unusable."""
    dt = np.diff(time_s[np.isfinite(time_s)])
    dt = dt[dt > 0]
    if len(dt) < 2:
        raise UsageError(f"{where}: column time_s does not give a frame rate; pass --fps")
    return float(1.0 / np.median(dt))


def run_tug(args: argparse.Namespace) -> int:
    from analysis.output import frame_times, result_dict, write_outputs
    from analysis.report import write_report
    from analysis.tug import analyse
    from iaso.csvio import read_pose3d
    from iaso.session import resolve_pose3d

    csv_path, info = resolve_pose3d(args.input)
    up = args.up or (info.up_axis if info else None)
    if up is None:
        raise UsageError(f"{csv_path}: no session.json beside it gives the up axis; pass --up")
    if args.fps is not None and args.fps <= 0:
        raise UsageError(f"--fps must be positive, got {args.fps:g}")
    table = read_pose3d(csv_path)
    fps = args.fps or fps_from_times(table.time_s, str(csv_path))
    posture = table.extra.get("posture")
    result = analyse(table.points, up, fps, str(csv_path), posture)
    times = frame_times(table.time_s, len(table), fps)
    data = result_dict(result, str(csv_path), times, table.frame)
    write_outputs(args.out, data, result.segmentation.codes, table.frame, times)
    paths = write_report(args.out, data, result, times, pdf=args.pdf)
    for t in data["trials"]:
        m = t["metrics"]
        state = "complete" if t["complete"] else "INCOMPLETE (" + "; ".join(t["problems"]) + ")"
        total = f"{m['total_time_s']:.2f} s" if m["total_time_s"] is not None else "n/a"
        log.info("trial %d: %s, total time %s", t["index"] + 1, state, total)
    log.info("wrote %s, %s and %s", args.out / "tug.json", args.out / "tug_phases.csv",
             ", ".join(str(p) for p in paths))
    return 0
