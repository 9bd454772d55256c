"""``iaso calibration import`` (other tools' files -> canonical TOML) and ``iaso calibrate``."""

from __future__ import annotations

import argparse
import importlib
import logging
from pathlib import Path

from calibration.importers import FORMATS
from iaso.argtypes import unit_float
from iaso.errors import InputFileError, UsageError
from iaso.paths import CALIBRATION_DIR

log = logging.getLogger(__name__)
EXPORT_FORMATS = ("toml", "opencv-yaml")


def parse_size(text: str) -> tuple[int, int]:
    """``"1280x720"`` -> (1280, 720)."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError as err:
        msg = f"expected WIDTHxHEIGHT like 720x720, got {text!r}"
        raise argparse.ArgumentTypeError(msg) from err
    if w <= 0 or h <= 0:
        raise argparse.ArgumentTypeError(f"size must be positive, got {text!r}")
    return w, h


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("calibration", help="import calibrations from other tools")
    csub = p.add_subparsers(dest="calibration_command", metavar="ACTION")
    csub.required = True
    imp = csub.add_parser(
        "import", help="convert another tool's calibration to the canonical TOML",
        description="Formats: " + ", ".join(f"{f.name} ({f.what})" for f in FORMATS.values())
        + ". Output: aniposelib TOML, or OpenCV YAML with --to opencv-yaml.",
    )
    imp.add_argument("--from", dest="fmt", required=True, choices=list(FORMATS),
                     help="source format")
    imp.add_argument("file", type=Path, help="calibration file or folder to import")
    imp.add_argument("--out", type=Path, help="output TOML (default calibration_data/<name>.toml)")
    imp.add_argument("--unit-m", type=float, help="metres per unit of the file's translations "
                     "(bodypose3d: 0.01 when the board was measured in cm)")
    imp.add_argument("--size", type=parse_size, help="image size WxH (bodypose3d; default "
                     "720x720; temugeb when no calibration_settings.yaml; opencv stereo_calib)")
    imp.add_argument("--to", dest="to", choices=EXPORT_FORMATS, default="toml",
                     help="output format (default toml)")
    imp.set_defaults(func=run_import)
    _refine_parser(csub)
    try:
        calibrate_cli = importlib.import_module("calibration.calibrate_cli")
    except ModuleNotFoundError as err:
        if err.name != "calibration.calibrate_cli":
            raise
    else:
        calibrate_cli.register(sub)


def _refine_parser(csub) -> None:
    p = csub.add_parser(
        "refine", help="refine a rig's camera orientations on a take's own landmarks",
        description="Bundle adjustment of every camera's extrinsics (and with "
        "--principal-point its principal point) on the MediaPipe landmarks of a take seen by "
        "3 or more cameras (calibration.refine). The world frame, its up axis and its metres "
        "stay those of --calibration. Inputs: session folders (their pose2d_camN.csv, "
        "cameras matched to the rig by name), or one pose2d CSV per camera of the rig, in "
        "rig order; rows are paired across cameras by time_s.")
    p.add_argument("inputs", nargs="+", type=Path, metavar="SESSION_OR_POSE2D",
                   help="session folders, or one pose2d_camN.csv per camera")
    p.add_argument("--calibration", type=Path, required=True, help="rig TOML to refine")
    p.add_argument("--out", type=Path, required=True, help="refined rig TOML")
    p.add_argument("--principal-point", action="store_true",
                   help="refine the principal points too")
    p.add_argument("--min-visibility", type=unit_float, default=0.8,
                   help="views below this MediaPipe visibility are not used (default 0.8)")
    p.add_argument("--frames", metavar="A:B",
                   help="use only synchronised frames A to B-1 of each take (like a slice)")
    p.set_defaults(func=run_refine)


def _frame_slice(text: str | None) -> slice:
    if text is None:
        return slice(None)
    try:
        a, b = (int(v) if v.strip() else None for v in text.split(":"))
    except ValueError as err:
        raise UsageError(f"--frames must be A:B (whole numbers, either may be empty), got "
                         f"{text!r}") from err
    return slice(a, b)


def _pair_by_time(tables, names: list[str]):
    """Keypoints (C, F, 33, 3) of one take: each reference row (of the camera with the most
    rows) with every camera's row nearest in time, within half a frame, else NaN."""
    import numpy as np

    ref = max(range(len(tables)), key=lambda c: len(tables[c]))
    t = tables[ref].time_s
    dt = np.diff(t[np.isfinite(t)])
    if t.size < 2 or not np.isfinite(t).all() or not (dt > 0).all():
        raise InputFileError(f"{names[ref]}: time_s must be finite and increasing to pair the "
                             f"cameras' rows")
    out = np.full((len(tables), t.size, *tables[ref].keypoints.shape[1:]), np.nan)
    for c, tab in enumerate(tables):
        ok = np.flatnonzero(np.isfinite(tab.time_s))
        if ok.size == 0:
            continue
        ts = tab.time_s[ok]
        j = np.searchsorted(ts, t).clip(0, ts.size - 1)
        before = (j - 1).clip(0, ts.size - 1)
        j = np.where(np.abs(ts[before] - t) < np.abs(ts[j] - t), before, j)
        near = np.abs(ts[j] - t) <= 0.5 * float(np.median(dt))
        out[c, near] = tab.keypoints[ok[j[near]]]
    return out


def _take_keypoints(inputs: list[Path], rig) -> list:
    """One keypoint array (C, F, 33, 3) per take, cameras in rig order."""
    from iaso import csvio
    from iaso.session import pose2d_name, read_session_info

    if all(p.is_dir() for p in inputs):
        takes = []
        for folder in inputs:
            info = read_session_info(folder)
            by_name = {s.name: s.index for s in info.sources}
            missing = [n for n in rig.names if n not in by_name]
            if missing:
                raise UsageError(f"{folder}: session cameras {', '.join(by_name)} do not "
                                 f"include the rig's {', '.join(missing)}")
            paths = [folder / pose2d_name(by_name[n]) for n in rig.names]
            takes.append(_pair_by_time([csvio.read_pose2d(p) for p in paths], rig.names))
        return takes
    if any(p.is_dir() for p in inputs):
        raise UsageError("give either session folders or pose2d CSV files, not both")
    if len(inputs) != len(rig):
        raise UsageError(f"the rig has {len(rig)} cameras ({', '.join(rig.names)}): give one "
                         f"pose2d CSV per camera, in that order ({len(inputs)} given)")
    return [_pair_by_time([csvio.read_pose2d(p) for p in inputs], [str(p) for p in inputs])]


def run_refine(args: argparse.Namespace) -> int:
    import numpy as np

    from calibration.refine import RigRefineSettings, refine_rig
    from calibration.toml_io import load_rig, save_rig

    rig = load_rig(args.calibration)
    if len(rig) < 3:
        raise UsageError(f"{args.calibration}: refining needs 3 or more cameras (two cannot "
                         f"see an error along their epipolar lines); it has {len(rig)}")
    frames = _frame_slice(args.frames)
    kp = np.concatenate([k[:, frames] for k in _take_keypoints(args.inputs, rig)], axis=1)
    settings = RigRefineSettings(min_visibility=args.min_visibility,
                                 principal_point=args.principal_point)
    result = refine_rig(rig, kp, settings)
    for line in result.report():
        print(f"  {line}")
    out = save_rig(result.rig, args.out)
    print(f"wrote {out}: {len(rig)} cameras refined on {result.n_frames} of {kp.shape[1]} "
          f"frames; world frame '{rig.world_frame}', up {rig.up_axis}")
    return 0


def run_import(args: argparse.Namespace) -> int:
    from calibration import importers
    from calibration.toml_io import save_rig

    options = {k: v for k, v in (("unit_m", args.unit_m), ("size", args.size)) if v is not None}
    rig = importers.read(args.fmt, args.file, **options)
    suffix = ".yml" if args.to == "opencv-yaml" else ".toml"
    out = args.out or CALIBRATION_DIR / f"{Path(args.file).name.split('.')[0]}{suffix}"
    if args.to == "opencv-yaml":
        from calibration.importers import opencv_yaml

        opencv_yaml.write(rig, out)
    else:
        save_rig(rig, out)
    for cam in rig.cameras:
        log.info("  %s: %dx%d px, f=%.1f px, position %s m", cam.name, *cam.size,
                 cam.matrix[0, 0], ", ".join(f"{v:.3f}" for v in cam.position))
    print(f"wrote {out} ({len(rig)} cameras, world frame '{rig.world_frame}', up {rig.up_axis})")
    return 0
