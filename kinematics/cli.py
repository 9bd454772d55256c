"""``iaso angles SESSION``: write the session's joint angles to ``angles.csv``."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("angles", help="joint angles of a session -> angles.csv",
                       description="Computes hip, knee, ankle, trunk, pelvis, shoulder and "
                       "elbow angles (degrees, definitions in docs/angles.md) from the "
                       "session's pose3d.csv and writes angles.csv beside it.")
    p.add_argument("session", type=Path, help="session folder")
    p.set_defaults(func=run_angles)


def run_angles(args: argparse.Namespace) -> int:
    import numpy as np

    from kinematics.session import write_session_angles

    path, table = write_session_angles(args.session)
    defined = np.isfinite(table.degrees).mean(axis=0) if len(table) else np.zeros(1)
    print(f"wrote {path}: {len(table)} frames, {table.degrees.shape[1]} angles "
          f"(each defined in {100 * defined.min():.0f}-{100 * defined.max():.0f} % of frames)")
    return 0
