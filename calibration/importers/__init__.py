"""Other tools' calibration files into a `Rig`: one module per format, listed once here.

Each format's module has ``read(path, **options) -> Rig`` (``opencv_yaml`` also ``write``);
`FORMATS` names them for ``iaso calibration import --from`` and says which options each takes,
so the command line needs no OpenCV until a file is read (`read` imports the module).

- ``qualisys`` (`calibration.importers.qualisys`): QTM's ``.qca.txt`` XML export.
- ``bodypose3d`` (`calibration.importers.bodypose3d`): ``cN.dat`` + ``rot_trans_cN.dat``.
- ``caliscope`` (`calibration.importers.caliscope`): ``camera_array.toml``.
- ``temugeb`` (`calibration.importers.temugeb`): ``cameraN_intrinsics.dat`` +
  ``cameraN_rot_trans.dat``.
- ``opencv-yaml`` (`calibration.importers.opencv_yaml`): ``cv::FileStorage`` YAML/XML.

`calibration.importers.blocks` reads the ``label:`` + numbers text files that bodypose3d and
TemugeB share.
"""

from __future__ import annotations

import importlib
import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from iaso.errors import UsageError

if TYPE_CHECKING:
    from iaso.rig import Rig


@dataclass(frozen=True)
class Format:
    """One importable format.

    Attributes
    ----------
    name : str
        The ``--from`` value.
    module : str
        Its module in this package.
    what : str
        What to give, for ``--help``.
    options : tuple of str
        Keyword options its ``read`` takes (``unit_m``, ``size``).
    unit_required : bool
        The files do not record their length unit: ``unit_m`` must be given.
    """

    name: str
    module: str
    what: str
    options: tuple[str, ...] = ()
    unit_required: bool = False


FORMATS: dict[str, Format] = {f.name: f for f in (
    Format("qualisys", "qualisys", ".qca.txt"),
    Format("bodypose3d", "bodypose3d", "folder of cN.dat + rot_trans_cN.dat; needs --unit-m",
           ("unit_m", "size"), unit_required=True),
    Format("caliscope", "caliscope", "camera_array.toml"),
    Format("temugeb", "temugeb", "folder of cameraN_intrinsics.dat + cameraN_rot_trans.dat; "
           "needs --unit-m, 0.01 for cm", ("unit_m", "size"), unit_required=True),
    Format("opencv-yaml", "opencv_yaml", "cv::FileStorage .yml/.xml", ("unit_m", "size")),
)}


def read(name: str, path: str | os.PathLike[str], **options: Any) -> Rig:
    """Read ``path`` as format ``name`` (a key of `FORMATS`) with its keyword ``options``.

    `UsageError` for an unknown format, an option it does not take, or a missing unit.
    """
    fmt = FORMATS.get(name)
    if fmt is None:
        raise UsageError(f"calibration format must be one of {', '.join(FORMATS)}, got {name!r}")
    extra = [k for k in options if k not in fmt.options]
    if extra:
        flags = " and ".join(f"--{k.replace('_', '-')}" for k in extra)
        raise UsageError(f"{flags} {'do' if len(extra) > 1 else 'does'} not apply to {name}")
    if fmt.unit_required and options.get("unit_m") is None:
        raise UsageError(f"--unit-m is required for {name}: its files do not record their "
                         f"length unit (0.01 if the board was measured in cm)")
    module = importlib.import_module(f"{__name__}.{fmt.module}")
    return module.read(path, **options)
