"""Folders more than one package uses: the download cache, the calibration folder, and the
real recordings beside a source checkout. Nothing is created here; callers make what they
write into.
"""

from __future__ import annotations

import os
from pathlib import Path

#: Where calibration commands write when no ``--out`` is given (relative to the working
#: folder, as the README's examples use it).
CALIBRATION_DIR = Path("calibration_data")

#: The real recordings next to a checkout of this repository (``../shared/data``), which
#: tests, scripts and benchmarks read (never shipped; see ``shared/data/README.md``).
SHARED_DATA = Path(__file__).resolve().parents[2] / "shared" / "data"


def cache_dir() -> Path:
    """The download cache (the demo data, npm's package of the heavy pose model):
    ``$IASO_CACHE_DIR``, else ``$XDG_CACHE_HOME/iaso-mocap``, else ``~/.cache/iaso-mocap``."""
    env = os.environ.get("IASO_CACHE_DIR")
    if env:
        return Path(env)
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "iaso-mocap"
