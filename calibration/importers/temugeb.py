"""TemugeB's python_stereo_camera_calibrate output folders into a `Rig`.

``cameraN_intrinsics.dat``: ``intrinsic:`` 3x3, ``distortion:`` 5; ``cameraN_rot_trans.dat``:
``R:`` 3x3, ``T:`` 3, world (camera 0) -> camera, T in the unit of
``checkerboard_box_size_scale`` in ``calibration_settings.yaml`` (its README uses cm): the
caller gives metres per unit. Image size from that YAML when found.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

from calibration.importers.blocks import camera_from_blocks, check_unit
from iaso.errors import CalibrationError
from iaso.rig import Rig, estimate_up_axis


def _settings_size(folder: Path) -> tuple[int, int] | None:
    """frame_width / frame_height from a calibration_settings.yaml in or above ``folder``."""
    for cand in (folder / "calibration_settings.yaml", folder.parent / "calibration_settings.yaml"):
        if cand.is_file():
            text = cand.read_text(encoding="utf-8", errors="replace")
            w = re.search(r"^frame_width\s*:\s*(\d+)", text, re.M)
            h = re.search(r"^frame_height\s*:\s*(\d+)", text, re.M)
            if w and h:
                return int(w.group(1)), int(h.group(1))
    return None


def read(folder: str | os.PathLike[str], *, unit_m: float,
         size: tuple[int, int] | None = None) -> Rig:
    """Read TemugeB's ``cameraN_intrinsics.dat`` + ``cameraN_rot_trans.dat`` from a folder.

    Parameters
    ----------
    unit_m : float
        Metres per unit of T (0.01 when ``checkerboard_box_size_scale`` was in cm).
    size : (width, height), optional
        Needed when no ``calibration_settings.yaml`` is in the folder or its parent.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise CalibrationError(f"{folder}: expected a folder with camera0_intrinsics.dat, "
                               f"camera0_rot_trans.dat, ...")
    check_unit(unit_m)
    ids = sorted(int(m.group(1)) for p in folder.iterdir()
                 if (m := re.fullmatch(r"camera(\d+)_intrinsics\.dat", p.name)))
    if not ids:
        raise CalibrationError(f"{folder}: no cameraN_intrinsics.dat files found")
    size = size or _settings_size(folder)
    if size is None:
        raise CalibrationError(f"{folder}: image size unknown (no calibration_settings.yaml "
                               f"with frame_width/frame_height); give --size WxH")
    cams = [camera_from_blocks(f"camera{i}", size, folder / f"camera{i}_intrinsics.dat",
                               folder / f"camera{i}_rot_trans.dat", unit_m) for i in ids]
    return Rig(cams, world_frame=f"camera {cams[0].name}", up_axis=estimate_up_axis(cams),
               metadata={"source": f"temugeb:{folder.name}"})
