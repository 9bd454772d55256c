"""Shared fixtures: the real recordings in ../shared/data and the pose2sim demo."""

from __future__ import annotations

import os
import shutil
import subprocess
import uuid
from pathlib import Path

import pytest

from iaso.paths import SHARED_DATA

os.environ.setdefault("GLOG_minloglevel", "2")


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """``../shared/data`` (real recordings); the test is skipped when it is absent."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"real recordings not present at {SHARED_DATA} (see shared/data/README.md)")
    return SHARED_DATA


@pytest.fixture(scope="session")
def demo() -> Path:
    """The pose2sim Demo_SinglePerson folder, fetched with pip on first use."""
    from capture.samples import SampleError, fetch_demo

    try:
        return fetch_demo()
    except SampleError as err:
        pytest.skip(f"demo data unavailable: {err}")


@pytest.fixture(scope="session")
def demo_rig_file(demo, tmp_path_factory) -> Path:
    """The demo's Qualisys calibration as the project's TOML (all four cameras)."""
    from calibration.importers import qualisys
    from calibration.toml_io import save_rig

    path = tmp_path_factory.mktemp("cal") / "demo.toml"
    save_rig(qualisys.read(demo / "calibration" / "Calib.qca.txt"), path)
    return path


@pytest.fixture(scope="session")
def demo_landmarks(demo):
    """MediaPipe landmarks of the four demo videos: (keypoints, world), each (4, 100, 33, 3)."""
    return _demo_landmarks(demo, "full")


@pytest.fixture(scope="session")
def heavy_model() -> str:
    """``"heavy"`` when MediaPipe's heavy landmark model is installed (``make models``);
    the test is skipped otherwise."""
    from capture.pose_models import INSTALL_HINT, is_installed

    if not is_installed("heavy"):
        pytest.skip(f"heavy pose model not installed: {INSTALL_HINT}")
    return "heavy"


@pytest.fixture(scope="session")
def demo_landmarks_heavy(demo, heavy_model):
    """As `demo_landmarks`, by the heavy landmark model."""
    return _demo_landmarks(demo, heavy_model)


def _demo_landmarks(demo: Path, model: str):
    from capture.pose import PoseSettings, estimate_videos
    from capture.samples import demo_videos

    return estimate_videos(demo_videos(demo), PoseSettings(model=model))


@pytest.fixture
def small_disk():
    """``small_disk("2m")``: a tmpfs of that size, to fill a disk for real (needs root; the
    test is skipped where it cannot be mounted). Unmounted after the test."""
    mounted = []

    def mount(size: str) -> Path:
        mnt = Path("/tmp") / f"iaso-full-{uuid.uuid4().hex[:8]}"
        mnt.mkdir()
        proc = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(mnt)],
                              capture_output=True, check=False)
        if proc.returncode != 0:
            mnt.rmdir()
            pytest.skip("cannot mount a small tmpfs here (needs root) to fill a disk")
        mounted.append(mnt)
        return mnt

    yield mount
    for mnt in mounted:
        subprocess.run(["umount", str(mnt)], check=False)
        shutil.rmtree(mnt, ignore_errors=True)
