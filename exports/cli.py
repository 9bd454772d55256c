"""The ``iaso export`` command family: ``trc``, ``c3d`` and ``mot`` here. Higher packages
add their formats from their own ``register`` through `export_formats` (``rosbag`` from
``robot.cli``, ``video`` from ``replay.cli``), so this module imports none of them."""

from __future__ import annotations

import argparse
from pathlib import Path

from iaso.errors import UsageError


def register(sub: argparse._SubParsersAction) -> None:
    exp = sub.add_parser("export", help="write a session in another format",
                         description="Write a session for other tools: TRC and .mot for "
                         "OpenSim, C3D for Mokka / Visual3D / Vicon, a ROS 2 bag.")
    esub = exp.add_subparsers(dest="format", metavar="FORMAT", parser_class=type(exp))
    esub.required = True
    _register_markers(esub, "trc", "landmarks as markers in a TRC file (OpenSim, Pose2Sim)",
                      default_axes="y", run=run_export_trc)
    _register_markers(esub, "c3d", "landmarks as C3D points (Mokka, Visual3D, Vicon)",
                      default_axes="z", run=run_export_c3d)
    mot = esub.add_parser("mot", help="joint angles as an OpenSim .mot (docs/angles.md)")
    mot.add_argument("session", type=Path, help="session folder")
    mot.add_argument("--out", type=Path, required=True, metavar="FILE.mot")
    mot.set_defaults(func=run_export_mot)
    exp.formats = esub  # for `export_formats`


def export_formats(sub: argparse._SubParsersAction) -> argparse._SubParsersAction | None:
    """The subcommands of ``iaso export``, for a package that adds a format (``None`` when
    this module's command is not in the build)."""
    return getattr(sub.choices.get("export"), "formats", None)


def _register_markers(esub, fmt: str, help_text: str, *, default_axes: str, run) -> None:
    p = esub.add_parser(fmt, help=help_text)
    p.add_argument("session", type=Path, help="session folder")
    p.add_argument("--out", type=Path, required=True, metavar=f"FILE.{fmt}")
    p.add_argument("--units", choices=("mm", "m"), default="mm",
                   help="length unit written in the file (default mm)")
    p.add_argument("--axes", choices=("y", "z", "session"), default=default_axes,
                   help=f"up axis of the file: y (OpenSim), z (C3D tools) or the session's "
                   f"own frame (default {default_axes})")
    p.add_argument("--prefix", default="", metavar="TEXT",
                   help="put TEXT before every marker label (e.g. 'P01:')")
    p.set_defaults(func=run)


def _out(args: argparse.Namespace) -> Path:
    if args.out.suffix.lower() != f".{args.format}":
        raise UsageError(f"--out {args.out}: expected a .{args.format} file name")
    return args.out


def _markers(args: argparse.Namespace):
    from exports.motion import UNIT_SCALE, load_motion, marker_labels, to_axes

    out = _out(args)
    labels = marker_labels(args.prefix)
    motion = load_motion(args.session)
    points = to_axes(motion.points_m, motion.info.up_axis, args.axes) * UNIT_SCALE[args.units]
    return out, motion, points, labels


def _done(out: Path, what: str) -> int:
    print(f"wrote {out}: {what} ({out.stat().st_size / 1e6:.1f} MB)")
    return 0


def _axes_text(args: argparse.Namespace, up_axis: str) -> str:
    return {"y": "Y up", "z": "Z up"}.get(args.axes, f"session axes, {up_axis} up")


def run_export_trc(args: argparse.Namespace) -> int:
    from exports.trc import write_trc

    out, motion, points, labels = _markers(args)
    write_trc(out, points, labels, motion.time_s, motion.rate_hz, args.units)
    return _done(out, f"{len(points)} frames, {len(labels)} markers, {args.units}, "
                 f"{_axes_text(args, motion.info.up_axis)}, {motion.rate_hz:.2f} Hz")


def run_export_c3d(args: argparse.Namespace) -> int:
    from exports.c3dfile import write_c3d
    from iaso.skeleton import Landmark

    out, motion, points, labels = _markers(args)
    desc = [f"MediaPipe Pose landmark {int(lm)} ({lm.column})" for lm in Landmark]
    write_c3d(out, points, labels, motion.rate_hz, args.units, descriptions=desc)
    return _done(out, f"{len(points)} frames, {len(labels)} points, {args.units}, "
                 f"{_axes_text(args, motion.info.up_axis)}, {motion.rate_hz:.2f} Hz")


def run_export_mot(args: argparse.Namespace) -> int:
    from exports.mot import write_mot
    from exports.motion import load_motion
    from kinematics.angles import ANGLE_NAMES, joint_angles

    out = _out(args)
    motion = load_motion(args.session)
    degrees = joint_angles(motion.points_m, motion.info.up_axis)
    columns = [n.removesuffix("_deg") for n in ANGLE_NAMES]
    write_mot(out, motion.time_s, degrees, columns,
              name=f"{Path(args.session).name} joint angles")
    return _done(out, f"{len(degrees)} frames, {len(columns)} angles, degrees")
