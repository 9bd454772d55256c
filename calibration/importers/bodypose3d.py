"""bodypose3d (TemugeB's body pose repository) calibration folders into a `Rig`.

``cN.dat``: ``intrinsic:`` 3x3 + ``distortion:`` 5 values; ``rot_trans_cN.dat``: ``R:`` 3x3 +
``T:`` 3 values, world -> camera. The files do not record their length unit (it is the unit
the board was measured in), so the caller states metres per unit. The up axis is estimated
from the cameras' own "up".
"""

from __future__ import annotations

import logging
import os
import re
from pathlib import Path

from calibration.importers.blocks import camera_from_blocks, check_unit
from iaso.errors import CalibrationError
from iaso.rig import Rig, estimate_up_axis

log = logging.getLogger(__name__)


def read(
    folder: str | os.PathLike[str], *, unit_m: float, size: tuple[int, int] = (720, 720),
) -> Rig:
    """Read bodypose3d's ``cN.dat`` + ``rot_trans_cN.dat`` pairs from a folder.

    Parameters
    ----------
    unit_m : float
        Metres per unit of the files' translations (0.01 if the board was measured in cm).
    size : (width, height)
        Image size the cameras were calibrated at (bodypose3d crops to 720x720).
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise CalibrationError(f"{folder}: expected a folder with c0.dat, rot_trans_c0.dat, ...")
    check_unit(unit_m)
    ids = sorted(int(m.group(1)) for p in folder.iterdir()
                 if (m := re.fullmatch(r"c(\d+)\.dat", p.name)))
    if not ids:
        raise CalibrationError(f"{folder}: no cN.dat intrinsics files found")
    cams = [camera_from_blocks(f"c{i}", size, folder / f"c{i}.dat",
                               folder / f"rot_trans_c{i}.dat", unit_m) for i in ids]
    up = estimate_up_axis(cams)
    log.info("bodypose3d files carry no up axis; estimated %s from the cameras' orientation", up)
    return Rig(cams, world_frame="bodypose3d calibration board", up_axis=up,
               metadata={"source": f"bodypose3d:{folder.name}"})
