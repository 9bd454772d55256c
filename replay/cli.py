"""``iaso replay SESSION``: the replay window, or ``--export`` to a video file headless; and
``iaso export video SESSION --blur-faces`` (the camera videos with faces hidden, added to
``iaso export`` here: it writes with capture's video writer)."""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from iaso.errors import UsageError
from iaso.session import UP_AXES

log = logging.getLogger(__name__)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("replay", help="watch a session: 3D stickman, videos, TUG phases",
                       description="Replay a session folder (or a pose3d.csv) in a window, "
                       "or render it to an .mp4/.gif with --export.")
    p.add_argument("session", type=Path, help="session folder or pose3d.csv")
    p.add_argument("--export", type=Path, metavar="FILE", help="write out.mp4 or out.gif")
    p.add_argument("--start", type=float, metavar="S", help="first second to export")
    p.add_argument("--end", type=float, metavar="S", help="last second to export")
    p.add_argument("--height", type=int, default=480, help="export height in pixels")
    p.add_argument("--phases", type=Path, metavar="CSV",
                   help="tug_phases.csv (default: the one in the session folder)")
    p.add_argument("--up", choices=UP_AXES,
                   help="up axis of the data (default: from session.json, else +z)")
    p.set_defaults(func=run_replay)
    _register_video_export(sub)


def _register_video_export(sub: argparse._SubParsersAction) -> None:
    from exports.cli import export_formats

    esub = export_formats(sub)
    if esub is None:  # exports not in this build
        return
    v = esub.add_parser("video", help="the camera videos with faces blurred, for sharing",
                        description="Write a session's camera videos with the tracked "
                        "person's face hidden (from the face landmarks of pose2d_camN.csv), "
                        "frame for frame, as DIR/camN_faces_blurred.mp4.")
    v.add_argument("session", type=Path, help="session folder")
    v.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    v.add_argument("--blur-faces", action="store_true",
                   help="hide the face (required: the unblurred videos are the session's "
                   "own camN.mp4)")
    v.add_argument("--camera", type=int, action="append", metavar="N",
                   help="only camera N (repeat; default: every camera)")
    v.set_defaults(func=run_export_video)


def run_export_video(args: argparse.Namespace) -> int:
    if not args.blur_faces:
        raise UsageError("iaso export video writes videos for sharing and needs --blur-faces "
                         f"(the unblurred videos are {args.session}/camN.mp4)")
    from iaso.progress import for_command
    from replay.blurred import export_blurred

    with for_command(args.quiet) as bar:
        done = export_blurred(args.session, args.out, cameras=args.camera, progress=bar)
    for video in done:
        print(video.summary())
    return 0


def run_replay(args: argparse.Namespace) -> int:
    from replay.session_data import load_session

    if (args.start is not None or args.end is not None) and args.export is None:
        raise UsageError("--start/--end go with --export")
    if args.height < 64:
        raise UsageError(f"--height must be at least 64 pixels, got {args.height}")
    data = load_session(args.session, phases=args.phases, up_axis=args.up)
    if args.export is not None:
        from iaso.progress import for_command
        from replay.export import export

        with for_command(args.quiet) as bar:
            n = export(data, args.export, start_s=args.start, end_s=args.end,
                       height=args.height, progress=bar)
        log.info("wrote %s (%d frames)", args.export, n)
        return 0
    return open_window(data)


def open_window(data) -> int:
    import tkinter as tk

    from replay.window import ReplayWindow

    try:
        root = tk.Tk()
    except tk.TclError as err:
        raise UsageError(f"cannot open a window ({err}); use --export for headless output") \
            from err
    ReplayWindow(root, data)
    root.mainloop()
    return 0
