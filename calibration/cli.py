"""``iaso calibration import`` (other tools' files -> canonical TOML) and ``iaso calibrate``."""

from __future__ import annotations

import argparse
import importlib
import logging
from pathlib import Path

from iaso.errors import UsageError

log = logging.getLogger(__name__)
DEFAULT_DIR = Path("calibration_data")
#: Keys of `calibration.importers.IMPORTERS` (listed here so ``--help`` needs no OpenCV).
IMPORT_FORMATS = ("qualisys", "bodypose3d", "caliscope", "temugeb", "opencv-yaml")
#: Formats whose files do not record their length unit (``--unit-m`` required).
UNITLESS_FORMATS = ("bodypose3d", "temugeb")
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
        description="Formats: qualisys (.qca.txt), bodypose3d (folder of cN.dat + "
        "rot_trans_cN.dat; needs --unit-m), caliscope (camera_array.toml), temugeb (folder "
        "of cameraN_intrinsics.dat + cameraN_rot_trans.dat; needs --unit-m, 0.01 for cm), "
        "opencv-yaml (cv::FileStorage .yml/.xml). Output: aniposelib TOML, or OpenCV YAML "
        "with --to opencv-yaml.",
    )
    imp.add_argument("--from", dest="fmt", required=True, choices=IMPORT_FORMATS,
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
    try:
        calibrate_cli = importlib.import_module("calibration.calibrate_cli")
    except ModuleNotFoundError as err:
        if err.name != "calibration.calibrate_cli":
            raise
    else:
        calibrate_cli.register(sub)


def run_import(args: argparse.Namespace) -> int:
    from calibration.importers import IMPORTERS
    from calibration.toml_io import save_rig

    kwargs = {}
    if args.fmt in UNITLESS_FORMATS:
        if args.unit_m is None:
            raise UsageError(f"--unit-m is required for {args.fmt}: its files do not record "
                             "their length unit (0.01 if the board was measured in cm)")
        kwargs["unit_m"] = args.unit_m
        if args.size:
            kwargs["size"] = args.size
    elif args.fmt == "opencv-yaml":
        kwargs = {k: v for k, v in (("unit_m", args.unit_m), ("size", args.size)) if v}
    elif args.unit_m is not None or args.size is not None:
        raise UsageError(f"--unit-m and --size do not apply to {args.fmt}")
    rig = IMPORTERS[args.fmt](args.file, **kwargs)
    suffix = ".yml" if args.to == "opencv-yaml" else ".toml"
    out = args.out or DEFAULT_DIR / f"{Path(args.file).name.split('.')[0]}{suffix}"
    if args.to == "opencv-yaml":
        from calibration.formats import save_opencv_yaml

        save_opencv_yaml(rig, out)
    else:
        save_rig(rig, out)
    for cam in rig.cameras:
        log.info("  %s: %dx%d px, f=%.1f px, position %s m", cam.name, *cam.size,
                 cam.matrix[0, 0], ", ".join(f"{v:.3f}" for v in cam.position))
    print(f"wrote {out} ({len(rig)} cameras, world frame '{rig.world_frame}', up {rig.up_axis})")
    return 0
