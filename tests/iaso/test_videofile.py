"""Video files through PyAV: RGB frames equal to OpenCV's, media times, damaged tails."""

from __future__ import annotations

import logging

import numpy as np

from iaso.videofile import VideoFileSource, frames_rgb
from tests.videos import TIMES, opencv_frames, striped_video


def test_frames_are_rgb_with_opencvs_pixels_and_media_times(tmp_path):
    path = striped_video(tmp_path / "v.mp4")
    with VideoFileSource(str(path), 2, time_offset_s=10.0) as src:
        assert src.size == (160, 120) and src.fps == 30.0
        frames = []
        while (f := src.read()) is not None:
            frames.append(f)
    assert [f.index for f in frames] == list(range(len(TIMES)))
    assert all(f.channels == "rgb" and f.camera == 2 for f in frames)
    np.testing.assert_allclose([f.time_s for f in frames], np.add(TIMES, 10.0), atol=1e-4)
    bgr = opencv_frames(path)
    assert len(bgr) == len(frames)
    for f, ref in zip(frames, bgr, strict=True):  # the same decoder, the same conversion
        np.testing.assert_array_equal(f.image, ref[:, :, ::-1])
    assert not frames[0].image.flags.writeable and frames[0].image.flags.c_contiguous


def test_a_damaged_tail_ends_the_stream_where_readable_frames_end(tmp_path, caplog):
    path = striped_video(tmp_path / "v.mp4", [k / 30 for k in range(90)])
    data = path.read_bytes()
    cut = tmp_path / "cut.mp4"
    cut.write_bytes(data[: len(data) * 2 // 3])
    with caplog.at_level(logging.WARNING):
        n = len(frames_rgb(cut))
    assert 30 <= n < 90  # fragments up to the cut play; nothing raised


