"""``iaso calibrate``: board, intrinsics, extrinsics, floor, check, export.

Handlers import OpenCV and the calibration modules on use, so ``iaso --help`` stays fast.
"""

from __future__ import annotations

import argparse
import logging
import math
import time
from pathlib import Path

from iaso.errors import RecordingError, UsageError
from iaso.paths import CALIBRATION_DIR
from iaso.privacy import make_output_dir, output_file

log = logging.getLogger(__name__)
SRC_HELP = "camera index, video file, image folder or quoted glob"
BOARD_HELP = ("chessboard:COLSxROWS:SQUARE_MM (inner corners), "
              "charuco:COLSxROWS:SQUARE_MM:MARKER_MM:DICT_4X4_1000[:inverted] (squares), "
              "or a board TOML (caliscope's charuco.toml)")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("calibrate", help="calibrate cameras with a chessboard or ChArUco board")
    csub = p.add_subparsers(dest="calibrate_command", metavar="ACTION")
    csub.required = True
    _board_parser(csub)
    _intrinsics_parser(csub)
    _extrinsics_parser(csub)
    _floor_parser(csub)
    _check_parser(csub)
    exp = csub.add_parser("export", help="write a calibration TOML as OpenCV YAML")
    exp.add_argument("--calibration", type=Path, required=True, help="canonical TOML")
    exp.add_argument("--to", choices=("opencv-yaml",), default="opencv-yaml")
    exp.add_argument("--out", type=Path, help="output (default: beside it, .yml)")
    exp.set_defaults(func=run_export)


def _common(p: argparse.ArgumentParser, *, many: bool) -> None:
    p.add_argument("--source", action="append", required=True, metavar="SRC",
                   help=SRC_HELP + (" (repeat once per camera, in rig order)" if many else ""))
    p.add_argument("--board", required=True, metavar="SPEC", help=BOARD_HELP)
    p.add_argument("--step", type=int, default=1, help="use every N-th video frame")


def _board_parser(csub) -> None:
    p = csub.add_parser("board", help="render a printable board at true scale")
    p.add_argument("--board", default="charuco:5x7:30:22:DICT_4X4_1000", metavar="SPEC",
                   help=BOARD_HELP + " (default charuco:5x7:30:22:DICT_4X4_1000, fits A4)")
    p.add_argument("--out", type=Path, required=True, help="board.png or board.pdf")
    p.add_argument("--dpi", type=int, default=300)
    p.set_defaults(func=run_board)


def _quality(p: argparse.ArgumentParser, default_rms: float) -> None:
    p.add_argument("--max-rms", type=float, default=default_rms,
                   help=f"refuse to save above this reprojection RMS (px, default {default_rms})")
    p.add_argument("--accept", action="store_true",
                   help="save even when the RMS is above --max-rms (with a loud warning)")


def _intrinsics_parser(csub) -> None:
    p = csub.add_parser("intrinsics", help="lens and focal length of one camera")
    _common(p, many=False)
    p.add_argument("--name", help="camera name (default from the source)")
    p.add_argument("--out", type=Path, help="TOML (default calibration_data/intrinsics_NAME.toml)")
    p.add_argument("--append", action="store_true",
                   help="add the camera to --out (replacing one of the same name)")
    p.add_argument("--coverage", type=Path, help="coverage image (default beside --out)")
    p.add_argument("--principal-point", choices=("auto", "free", "centre"), default="auto",
                   help="auto: fixed at the image centre with fewer than 10 views")
    p.add_argument("--model", choices=("auto", "full", "simple"), default="auto",
                   help="distortion model; auto: simple when the corners cover < 25%% of "
                   "the frame")
    p.add_argument("--max-views", type=int, default=40)
    p.add_argument("--views", type=int, default=25, help="live camera: views to collect")
    p.add_argument("--max-seconds", type=float, default=120, help="live camera: give up after")
    _quality(p, 1.0)
    p.set_defaults(func=run_intrinsics)


def _extrinsics_parser(csub) -> None:
    p = csub.add_parser("extrinsics", help="place 2..N cameras in one frame")
    _common(p, many=True)
    p.add_argument("--intrinsics", action="append", type=Path, metavar="FILE.toml",
                   help="intrinsics: one TOML with all cameras, or one per --source "
                   "(default: calibrate them from the same sources)")
    p.add_argument("--names", help="comma-separated camera names (default cam_0, cam_1, ...)")
    p.add_argument("--origin-frame", type=int, metavar="K",
                   help="frame whose board lies on the floor: world origin there, Z up")
    p.add_argument("--out", type=Path, help="TOML (default calibration_data/rig.toml)")
    p.add_argument("--method", choices=("auto", "stereo", "bundle"), default="auto")
    _quality(p, 2.0)
    p.set_defaults(func=run_extrinsics)


def _floor_parser(csub) -> None:
    p = csub.add_parser("floor", help="set the world frame from a board lying on the floor")
    p.add_argument("--calibration", type=Path, required=True, help="rig TOML")
    _common(p, many=True)
    p.add_argument("--frame", type=int, help="frame to use (default: the one most cameras see)")
    p.add_argument("--out", type=Path, help="TOML (default: overwrite --calibration)")
    p.set_defaults(func=run_floor)


def _check_parser(csub) -> None:
    p = csub.add_parser("check", help="has the rig moved? reproject a board seen now")
    p.add_argument("--calibration", type=Path, required=True, help="rig TOML")
    _common(p, many=True)
    p.add_argument("--max-px", type=float, default=2.0,
                   help="exit 1 when a camera's RMS is above this (default 2 px)")
    p.add_argument("--max-scale-pct", type=float, default=2.0,
                   help="exit 1 when the triangulated squares are off by more (default 2 %%; "
                   "a camera moved along the baseline only rescales the scene)")
    p.set_defaults(func=run_check)


def _detect(board, spec: str, step: int, *, require: bool = True, quiet: bool = False):
    from calibration.detection import detect_frames
    from calibration.frames import FrameSource
    from iaso.progress import for_command

    with FrameSource(spec, step=step) as src, for_command(quiet) as bar:
        return detect_frames(board, src, spec, require=require, progress=bar)


def _default_name(spec: str) -> str:
    stem = Path(spec.split("*")[0]).stem or Path(spec).parent.name
    return f"cam{spec}" if spec.isdigit() else (stem.rstrip("_-") or "cam_0")


def run_board(args: argparse.Namespace) -> int:
    from calibration.boards import parse_board, save_board

    board = parse_board(args.board)
    path = save_board(board, args.out, dpi=args.dpi)
    w, h = board.size_m
    print(f"wrote {path}: {board.describe()}; pattern {w * 1000:.0f} x {h * 1000:.0f} mm; "
          f"print at 100 % and check one square with a ruler")
    return 0


def _live_detections(board, spec: str, args: argparse.Namespace):
    """Views from a live camera, taken when the board is still and new."""
    from calibration.detection import SourceDetections, detect
    from calibration.frames import FrameSource
    from calibration.intrinsics import LiveViewSelector

    selector = LiveViewSelector()
    t0 = time.monotonic()
    n, size = 0, None
    with FrameSource(spec) as src:
        print(f"camera {spec}: show the board, hold it still in many places, distances and "
              f"angles (views are taken automatically; {args.views} wanted)")
        for fr in src:
            n += 1
            size = (fr.image.shape[1], fr.image.shape[0])
            if selector.offer(detect(board, fr.image, fr.index, fr.name)):
                log.info("view %d/%d taken", len(selector.taken), args.views)
            if len(selector.taken) >= args.views or time.monotonic() - t0 > args.max_seconds:
                break
    return SourceDetections(spec, selector.taken, n, size or (0, 0), [])


def run_intrinsics(args: argparse.Namespace) -> int:
    import cv2

    from calibration.boards import parse_board
    from calibration.frames import source_kind
    from calibration.intrinsics import calibrate_intrinsics, check_rms, coverage_image
    from calibration.toml_io import load_rig, save_rig
    from iaso.rig import Rig

    if len(args.source) != 1:
        raise UsageError("intrinsics calibrate one camera: give exactly one --source")
    spec = args.source[0]
    board = parse_board(args.board)
    kind = source_kind(spec)
    found = _live_detections(board, spec, args) if kind == "device" else _detect(
        board, spec, args.step, quiet=args.quiet)
    name = args.name or _default_name(spec)
    result = calibrate_intrinsics(board, found.detections, name=name,
                                  principal_point=args.principal_point, model=args.model,
                                  max_views=args.max_views, drop_blurred=kind != "images",
                                  select=kind != "device")
    _print_intrinsics(result, found)
    check_rms(result.rms_px, f"{name} intrinsics", max_rms_px=args.max_rms, accept=args.accept)
    out = args.out or CALIBRATION_DIR / f"intrinsics_{name}.toml"
    cams = [result.camera]
    meta: dict[str, object] = {"board": board.spec(), "rms_px": round(result.rms_px, 4)}
    if args.append and out.is_file():  # replace a camera of that name in place, else add
        old = load_rig(out).cameras
        names = [c.name for c in old]
        cams = [result.camera if c.name == name else c for c in old]
        cams += [] if name in names else [result.camera]
        meta.pop("rms_px")
    rig = Rig(cams, world_frame="unspecified (intrinsics only)", up_axis="-y", metadata=meta)
    save_rig(rig, out)
    cover = args.coverage or out.with_name(f"{out.stem}_{name}_coverage.png")
    background = _first_frame(spec) if kind != "device" else None
    make_output_dir(cover.parent)
    with output_file(cover) as tmp:  # drawn on the room's first frame: private
        if not cv2.imwrite(str(tmp), coverage_image(result, background)):
            raise RecordingError(f"{cover}: cannot write the coverage image")
    print(f"wrote {out} ({name}) and coverage image {cover}")
    return 0


def _first_frame(spec: str):
    """The source's first frame in OpenCV's BGR (the coverage image is drawn on it)."""
    import cv2

    from calibration.frames import FrameSource

    with FrameSource(spec, max_frames=1) as src:
        image = next((fr.image for fr in src), None)
    return None if image is None else cv2.cvtColor(image, cv2.COLOR_RGB2BGR)


def _print_intrinsics(result, found) -> None:
    K = result.camera.matrix
    print(f"{result.camera.name}: board in {len(found.detections)} of {found.n_frames} frames, "
          f"{len(result.view_names)} views used, {len(result.dropped)} outliers dropped")
    pp = "fixed at the image centre (few views)" if result.principal_point_fixed else "estimated"
    print(f"  RMS {result.rms_px:.3f} px; fx {K[0, 0]:.1f} fy {K[1, 1]:.1f} px; principal point "
          f"({K[0, 2]:.1f}, {K[1, 2]:.1f}) {pp}; coverage {100 * result.coverage:.0f}% of frame")
    worst = sorted(zip(result.view_errors_px, result.view_names, strict=True), reverse=True)
    more = f" ... {len(worst) - 8} more, best {worst[-1][0]:.2f}" if len(worst) > 8 else ""
    print("  per-view RMS (px): " + ", ".join(f"{n} {e:.2f}" for e, n in worst[:8]) + more)
    for n, e in result.dropped:
        print(f"  dropped {n} ({e:.2f} px)")
    if result.coverage < 0.25:
        log.warning("corners cover only %.0f%% of the frame: move the board into the edges and "
                    "corners for a better lens model", 100 * result.coverage)


def _load_intrinsics(paths: list[Path] | None, n: int, names: list[str]):
    from calibration.toml_io import load_rig

    if not paths:
        return None
    cams = [c for p in paths for c in load_rig(p).cameras]
    if len(cams) != n:
        listed = ", ".join(c.name for c in cams)
        raise UsageError(f"--intrinsics hold {len(cams)} cameras ({listed}) but {n} --source "
                         f"were given")
    for c, nm in zip(cams, names, strict=True):
        c.name = nm if nm else c.name
    return cams


def _all_views(board, specs: list[str], step: int, quiet: bool = False):
    """Detections for every source, with the synchronisation check."""
    from calibration.extrinsics import check_synchronised

    found = [_detect(board, s, step, require=False, quiet=quiet) for s in specs]
    check_synchronised(specs, [f.n_frames for f in found])
    for f in found:
        if not f.detections:
            from iaso.errors import BoardNotFoundError

            raise BoardNotFoundError(f"{f.spec}: the board is not found in any of its "
                                     f"{f.n_frames} frames")
    return found


def run_extrinsics(args: argparse.Namespace) -> int:
    import numpy as np

    from calibration.boards import parse_board
    from calibration.extrinsics import calibrate_extrinsics
    from calibration.floor import Candidate, level_rig
    from calibration.frames import source_kind
    from calibration.intrinsics import calibrate_intrinsics, check_rms
    from calibration.toml_io import save_rig

    if len(args.source) < 2:
        raise UsageError("extrinsics need two or more --source (one per camera)")
    board = parse_board(args.board)
    names = args.names.split(",") if args.names else [""] * len(args.source)
    if len(names) != len(args.source):
        raise UsageError(f"--names lists {len(names)} names for {len(args.source)} sources")
    found = _all_views(board, args.source, args.step, args.quiet)
    cams = _load_intrinsics(args.intrinsics, len(args.source), names)
    if cams is None:
        cams = []
        for k, f in enumerate(found):
            r = calibrate_intrinsics(board, f.detections, name=names[k] or f"cam_{k}",
                                     drop_blurred=source_kind(f.spec) != "images")
            log.info("%s: intrinsics from its own views: RMS %.3f px, f %.1f px",
                     r.camera.name, r.rms_px, r.camera.matrix[0, 0])
            cams.append(r.camera)
    result = calibrate_extrinsics(board, [f.by_frame() for f in found], cams, method=args.method)
    rig = result.rig
    for cam, rms, n in zip(rig.cameras, result.rms_px, result.n_frames, strict=True):
        print(f"  {cam.name}: reprojection RMS {rms:.3f} px over {n} frames; position "
              f"({', '.join(f'{v:.3f}' for v in cam.position)}) m")
    if len(rig) == 2:
        print(f"  baseline {np.linalg.norm(rig.cameras[1].position) * 1000:.1f} mm")
    check_rms(float(np.nanmax(result.rms_px)), "extrinsics", max_rms_px=args.max_rms,
              accept=args.accept)
    if args.origin_frame is not None:
        if args.origin_frame not in result.board_poses:
            raise UsageError(f"--origin-frame {args.origin_frame}: the board is not seen by two "
                             f"cameras in that frame")
        R, t = result.board_poses[args.origin_frame]
        seen = [k for k, f in enumerate(found) if args.origin_frame in f.by_frame()]
        floor = level_rig(rig, board, [Candidate(R, t, f"board in frame {args.origin_frame}")],
                          seen)
        _print_floor(floor)
        rig = floor.rig
    rig.metadata.update({"board": board.spec(),
                         "rms_px": float(round(float(np.nanmax(result.rms_px)), 4))})
    out = save_rig(rig, args.out or CALIBRATION_DIR / "rig.toml")
    print(f"wrote {out} ({len(rig)} cameras, world frame '{rig.world_frame}', up {rig.up_axis})")
    return 0


def _print_floor(floor) -> None:
    for line in floor.rejected:
        print(f"  rejected: {line}")
    print("  camera heights above the floor: " + ", ".join(
        f"{c.name} {h:.2f} m" for c, h in zip(floor.rig.cameras, floor.heights_m, strict=True)))


def _rig_board_views(args: argparse.Namespace):
    """The ``--calibration`` rig, the ``--board`` and each camera's detections by frame, with
    one ``--source`` per camera of the rig."""
    from calibration.boards import parse_board
    from calibration.toml_io import load_rig

    rig = load_rig(args.calibration)
    if len(args.source) != len(rig):
        raise UsageError(f"{args.calibration} has {len(rig)} cameras ({', '.join(rig.names)}); "
                         f"give one --source per camera, in that order ({len(args.source)} given)")
    board = parse_board(args.board)
    return rig, board, [f.by_frame() for f in _all_views(board, args.source, args.step,
                                                         args.quiet)]


def run_floor(args: argparse.Namespace) -> int:
    from calibration.floor import floor_from_detections
    from calibration.toml_io import save_rig

    rig, board, views = _rig_board_views(args)
    frames = sorted(set().union(*views))
    if args.frame is not None:
        if args.frame not in frames:
            raise UsageError(f"--frame {args.frame}: no camera sees the board in that frame")
        frame = args.frame
    else:  # the frame most cameras see, then the most corners
        frame = max(frames, key=lambda f: (sum(f in v for v in views),
                                           sum(v[f].n for v in views if f in v)))
    dets = [v.get(frame) for v in views]
    print(f"floor board in frame {frame}, seen by "
          f"{', '.join(c.name for c, d in zip(rig.cameras, dets, strict=True) if d)}")
    floor = floor_from_detections(rig, board, dets)
    _print_floor(floor)
    out = save_rig(floor.rig, args.out or args.calibration)
    print(f"wrote {out}: origin on the board ({board.kind} frame origin), Z up")
    return 0


def run_check(args: argparse.Namespace) -> int:
    from calibration.check import check_calibration

    rig, board, views = _rig_board_views(args)
    res = check_calibration(rig, board, views)
    for cam, rms, mm, n in zip(rig.cameras, res.rms_px, res.rms_mm, res.n_frames, strict=True):
        print(f"  {cam.name}: reprojection RMS {rms:.2f} px ({mm:.2f} mm at the board) over "
              f"{n} frames")
    shape = ("" if math.isnan(res.square_error_pct)
             else f"; square size {res.square_error_pct:+.2f} %")
    print(f"  board shape error {res.board_rms_mm:.2f} mm RMS over {res.n_views} frames{shape}")
    if res.worst_px() > args.max_px:
        log.warning("the calibration no longer fits (%.2f px > %.2f px): the cameras moved or "
                    "refocused; recalibrate", res.worst_px(), args.max_px)
        return 1
    if abs(res.square_error_pct) > args.max_scale_pct:
        log.warning("the board measures %+.1f %% off its true size (limit %.1f %%): a camera "
                    "moved or the wrong --board size was given; recalibrate",
                    res.square_error_pct, args.max_scale_pct)
        return 1
    print("calibration OK")
    return 0


def run_export(args: argparse.Namespace) -> int:
    from calibration.importers import opencv_yaml
    from calibration.toml_io import load_rig

    rig = load_rig(args.calibration)
    out = opencv_yaml.write(rig, args.out or args.calibration.with_suffix(".yml"))
    print(f"wrote {out} ({len(rig)} cameras, OpenCV FileStorage YAML)")
    return 0
