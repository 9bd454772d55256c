"""The embedded demo: Pose2Sim's ``Demo_SinglePerson`` (BSD-3), fetched from the package
registry as the ``pose2sim`` wheel and unpacked into a cache folder.

Four synchronised 60 fps 1088x1920 portrait videos of one person, 100 frames each, with a
Qualisys calibration (``calibration/Calib.qca.txt``) and checkerboard images.
"""

from __future__ import annotations

import logging
import subprocess
import sys
import zipfile
from pathlib import Path

from iaso import paths
from iaso.errors import IasoError

log = logging.getLogger(__name__)

POSE2SIM_VERSION = "0.10.49"
DEMO_PREFIX = "Pose2Sim/Demo_SinglePerson/"
_WANTED = ("calibration/", "videos/", "Config.toml")


class SampleError(IasoError):
    """The demo data could not be fetched or unpacked."""


def demo_dir(cache_dir: Path | None = None) -> Path:
    """Where the demo lives once fetched (it may not exist yet)."""
    return (cache_dir or paths.cache_dir()) / f"pose2sim-{POSE2SIM_VERSION}" / "Demo_SinglePerson"


def fetch_demo(cache_dir: Path | None = None) -> Path:
    """Download (once) and unpack the demo; return its folder.

    Raises `SampleError` with pip's last line when the registry cannot be reached.
    """
    cache = cache_dir or paths.cache_dir()
    target = demo_dir(cache)
    if (target / "videos" / "cam04.mp4").is_file() and (target / "calibration").is_dir():
        return target
    wheel_dir = cache / "wheels"
    wheel_dir.mkdir(parents=True, exist_ok=True)
    wheel = next(iter(wheel_dir.glob(f"pose2sim-{POSE2SIM_VERSION}-*.whl")), None)
    if wheel is None:
        log.info("downloading pose2sim==%s (demo data, ~50 MB) with pip", POSE2SIM_VERSION)
        proc = subprocess.run(
            [sys.executable, "-m", "pip", "download", "--quiet", "--no-deps",
             f"pose2sim=={POSE2SIM_VERSION}", "-d", str(wheel_dir)],
            capture_output=True, text=True, check=False,
        )
        wheel = next(iter(wheel_dir.glob(f"pose2sim-{POSE2SIM_VERSION}-*.whl")), None)
        if proc.returncode != 0 or wheel is None:
            last = (proc.stderr.strip().splitlines() or ["no output"])[-1]
            raise SampleError(f"pip download pose2sim=={POSE2SIM_VERSION} failed: {last}")
    tmp = target.with_name(target.name + ".partial")
    try:
        with zipfile.ZipFile(wheel) as zf:
            for member in zf.namelist():
                if not member.startswith(DEMO_PREFIX):
                    continue
                rel = member[len(DEMO_PREFIX):]
                if not rel.startswith(_WANTED) or member.endswith("/"):
                    continue
                out = tmp / rel
                out.parent.mkdir(parents=True, exist_ok=True)
                out.write_bytes(zf.read(member))
    except (zipfile.BadZipFile, OSError) as err:
        raise SampleError(f"{wheel}: cannot unpack ({err})") from err
    if target.exists():
        import shutil

        shutil.rmtree(target)
    tmp.rename(target)
    return target


DEMO_CAMERAS = ("cam01", "cam02", "cam03", "cam04")  # the Qualisys calibration's order


def demo_videos(demo: Path) -> list[Path]:
    """The demo's four videos in `DEMO_CAMERAS` order (its Qualisys calibration's)."""
    return [demo / "videos" / f"{cam}.mp4" for cam in DEMO_CAMERAS]
