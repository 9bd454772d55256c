"""caliscope's ``camera_array.toml`` into a `Rig`.

``[cameras.N]``: ``size``, ``matrix``, ``distortions``, ``rotation`` as a 3x3 matrix and
``translation`` in metres, world -> camera (checked: the camera centres ``-R^T t`` of the
charuco_4cam sample match this project's own calibration of its videos to ~1.5 cm).
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

from calibration.toml_io import camera_from_dict, read_toml
from iaso.errors import CalibrationError
from iaso.rig import Rig, estimate_up_axis

log = logging.getLogger(__name__)


def read(path: str | os.PathLike[str]) -> Rig:
    """Read caliscope's ``camera_array.toml`` (cameras marked ``ignore`` are skipped)."""
    path = Path(path)
    data = read_toml(path)
    table = data.get("cameras")
    if not isinstance(table, dict) or not table:
        raise CalibrationError(f"{path}: no [cameras.N] tables (not a caliscope camera_array)")
    cams = []
    for key in sorted(table, key=lambda k: int(k) if str(k).isdigit() else 10**9):
        entry = dict(table[key])
        where = f"{path}: [cameras.{key}]"
        if entry.get("ignore", False):
            log.info("%s is marked ignore; skipped", where)
            continue
        if "rotation" not in entry or "translation" not in entry:
            raise CalibrationError(f"{where} has no rotation/translation: run caliscope's "
                                   f"extrinsic calibration first")
        entry["name"] = f"cam_{entry.get('cam_id', key)}"
        cams.append(camera_from_dict(entry, where))
    if not cams:
        raise CalibrationError(f"{path}: every camera is marked ignore")
    return Rig(cams, world_frame="caliscope world", up_axis=estimate_up_axis(cams),
               metadata={"source": f"caliscope:{path.name}"})
