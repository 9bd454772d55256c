"""``iaso app``: the desktop app."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("app", help="the desktop app: record with live preview, replay, analyse")
    p.add_argument("--folder", type=Path, default=Path("~/iaso-sessions"),
                   help="recordings folder (default ~/iaso-sessions)")
    p.add_argument("--source", action="append", default=[], help="preselect a source (repeat)")
    p.add_argument("--calibration", type=Path, help="preselect a calibration TOML")
    p.set_defaults(func=run_app)


def run_app(args: argparse.Namespace) -> int:
    from app.main import run

    return run(args.folder, args.source, args.calibration)
