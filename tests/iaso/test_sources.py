"""Sources: video files, image folders and devices, with their time stamps and errors."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from capture.video import VideoWriter
from iaso.errors import CameraError, InputFileError
from iaso.sources import ImageFolderSource, open_source, source_kind


def _video(path, times, size=(160, 120)):
    with VideoWriter(path, size, 30) as w:
        for k, t in enumerate(times):
            img = np.zeros((size[1], size[0], 3), np.uint8)
            img[:, : 5 * (k + 1)] = 200
            w.write(img, t)
    return path


def test_kind_of_each_spec(tmp_path):
    assert source_kind("0") == "device"
    assert source_kind(str(tmp_path)) == "images"
    assert source_kind(str(tmp_path / "*.png")) == "images"
    assert source_kind(str(tmp_path / "a.mp4")) == "video"


def test_video_file_frames_carry_media_time_and_monotonic_stamps(tmp_path):
    times = [0.0, 1 / 30, 2 / 30, 5 / 30, 6 / 30]  # two frames missing in the middle
    path = _video(tmp_path / "v.mp4", times)
    with open_source(str(path), 3) as src:
        assert src.size == (160, 120)
        frames = []
        while (f := src.read()) is not None:
            frames.append(f)
    assert [f.index for f in frames] == list(range(5))
    np.testing.assert_allclose([f.time_s for f in frames], times, atol=1e-3)
    assert all(f.camera == 3 for f in frames)
    stamps = [f.t_capture_s for f in frames]
    assert stamps == sorted(stamps)
    assert not frames[0].image.flags.writeable


def test_image_folder_sorted_with_fps(tmp_path):
    for k in (2, 0, 1):
        cv2.imwrite(str(tmp_path / f"img_{k}.png"), np.full((20, 30, 3), 40 * k, np.uint8))
    with ImageFolderSource(str(tmp_path), 0, fps=10.0) as src:
        frames = [src.read() for _ in range(3)]
        assert src.read() is None
    assert [int(f.image[0, 0, 0]) for f in frames] == [0, 40, 80]
    np.testing.assert_allclose([f.time_s for f in frames], [0.0, 0.1, 0.2])


def test_image_folder_of_mixed_sizes_names_the_odd_file(tmp_path):
    cv2.imwrite(str(tmp_path / "a.png"), np.zeros((20, 30, 3), np.uint8))
    cv2.imwrite(str(tmp_path / "b.png"), np.zeros((21, 30, 3), np.uint8))
    with ImageFolderSource(str(tmp_path), 0) as src:
        src.read()
        with pytest.raises(InputFileError, match=r"b\.png: image is 30x21, expected 30x20"):
            src.read()


def test_missing_and_unreadable_inputs(tmp_path):
    with pytest.raises(InputFileError, match="video file not found"):
        open_source(str(tmp_path / "none.mp4"), 0).open()
    bad = tmp_path / "bad.mp4"
    bad.write_text("not a video")
    with pytest.raises(InputFileError, match="cannot be decoded as video"):
        open_source(str(bad), 0).open()
    with pytest.raises(InputFileError, match="no images"):
        open_source(str(tmp_path / "*.jpg"), 0).open()


def test_missing_camera_device():
    with pytest.raises(CameraError, match="camera 63: cannot open"):
        open_source("63", 0).open()
