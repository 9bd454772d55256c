"""Video files through PyAV: RGB frames equal to OpenCV's, media times, damaged tails and
middles, edit lists, B-frames, variable frame rate, rotation, streams not starting on a keyframe."""

from __future__ import annotations

import logging

import numpy as np

from iaso.videofile import VideoFileSource, frames_rgb
from tests.videos import (
    TIMES,
    damaged,
    encoded_video,
    frame_numbers,
    opencv_frames,
    read_all,
    remuxed,
    striped_video,
)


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


def test_a_frame_is_converted_when_looked_at_even_after_the_file_is_closed(tmp_path):
    """A live take converts only the frames a pose worker takes (`Frame.pixels`): a frame
    looked at after later ones were decoded, and after the file was closed, still has its
    own pixels, converted once."""
    path = striped_video(tmp_path / "v.mp4")
    with VideoFileSource(str(path), 0) as src:
        frames = []
        while (f := src.read()) is not None:
            frames.append(f)
    assert all(callable(f.pixels) for f in frames)  # nothing converted while reading
    bgr = opencv_frames(path)
    for k in (len(frames) - 1, 0, len(frames) // 2):  # out of order, file closed
        image = frames[k].image
        np.testing.assert_array_equal(image, bgr[k][:, :, ::-1])
        assert frames[k].image is image and not image.flags.writeable
    assert callable(frames[1].pixels)  # a frame no one looked at was never converted


def test_a_damaged_tail_ends_the_stream_where_readable_frames_end(tmp_path, caplog):
    path = striped_video(tmp_path / "v.mp4", [k / 30 for k in range(90)])
    data = path.read_bytes()
    cut = tmp_path / "cut.mp4"
    cut.write_bytes(data[: len(data) * 2 // 3])
    with caplog.at_level(logging.WARNING):
        n = len(frames_rgb(cut))
    assert 30 <= n < 90  # fragments up to the cut play; nothing raised




def test_an_edit_list_hides_its_frames_as_players_do(tmp_path):
    """The phone case: pts -10 ... 89 with an edit list; 90 frames are shown, from 0 s."""
    path = encoded_video(tmp_path / "phone.mp4", 100, first_pts=-10,
                         options={"use_editlist": "1"})
    images, times, src = read_all(path)
    assert len(images) == 90 and src.hidden_frames == 10 and src.frames_lost == 0
    assert frame_numbers(images, 100) == list(range(10, 100))
    np.testing.assert_allclose(times, np.arange(90) / 30, atol=1e-6)
    assert src.copy_refusal() == "an edit list hides 10 of its coded frames"


def test_b_frames_and_variable_frame_rate_come_in_presentation_order_at_their_times(tmp_path):
    times_s = np.cumsum(np.random.default_rng(1).uniform(0.01, 0.06, 60))
    times_s -= times_s[0]
    for path in (encoded_video(tmp_path / "b.mp4", 60, bframes=3),
                 encoded_video(tmp_path / "vfr.mp4", 60, bframes=2, times_s=times_s)):
        images, times, src = read_all(path)
        assert frame_numbers(images, 60) == list(range(60)) and src.frames_lost == 0
        want = times_s if "vfr" in path.name else np.arange(60) / 30
        np.testing.assert_allclose(times, want, atol=1e-4)
        assert src.copy_refusal() is None


def test_rotation_metadata_turns_frames_upright(tmp_path):
    path = encoded_video(tmp_path / "portrait.mp4", 10, rotation_deg=90)
    images, _, src = read_all(path)
    assert src.size == (48, 64) and images[0].shape == (64, 48, 3)
    assert frame_numbers(images, 10, rotation_deg=90) == list(range(10))
    assert "rotation metadata" in src.copy_refusal()
    np.testing.assert_array_equal(  # OpenCV's frame turned the same way
        images[3], np.rot90(opencv_frames(path)[3][:, :, ::-1], 1))


def test_a_stream_not_starting_on_a_keyframe_starts_at_its_first_keyframe(tmp_path):
    whole = encoded_video(tmp_path / "whole.mp4", 90, gop=30)
    cut = remuxed(whole, tmp_path / "cut.mp4", skip_packets=7)  # frames 7..29 need frame 0
    images, _, src = read_all(cut)
    assert frame_numbers(images, 90) == list(range(30, 90))
    assert src.frames_lost == 23 and src.copy_refusal() == "it does not start on a keyframe"


def test_damaged_packets_are_skipped_and_counted(tmp_path):
    whole = encoded_video(tmp_path / "whole.mp4", 300, bframes=2)
    bad = damaged(whole, tmp_path / "bad.mp4")  # a fifth of the bytes, from a third in
    images, times, src = read_all(bad)
    # frames before and after the damage are all there, in order, at their own times (in
    # between, what the decoder makes of what is left, at those frames' times)
    numbers = np.round(times * 30).astype(int)
    np.testing.assert_allclose(times, numbers / 30, atol=1e-6)
    assert np.all(np.diff(numbers) > 0)
    assert list(numbers[:80]) == list(range(80)) and list(numbers[-30:]) == list(range(270, 300))
    assert frame_numbers(images[:80] + images[-30:], 300) == [*range(80), *range(270, 300)]
    assert 200 < len(images) < 300 and src.frames_lost == 300 - len(images)


def test_a_frame_whose_time_does_not_increase_is_dropped(tmp_path):
    whole = encoded_video(tmp_path / "whole.mp4", 60, gop=1)
    # packet 40 stamped with packet 39's time (a corrupt source's time stamps)
    dup = remuxed(whole, tmp_path / "dup.mp4",
                  pts_dts=lambda k: ((k + 1 if k != 40 else 40) * 512, k * 512))
    images, times, src = read_all(dup)
    assert frame_numbers(images, 60) == [k for k in range(60) if k != 40]
    assert src.frames_lost == 1 and np.all(np.diff(times) > 0)


def test_skip_passes_over_frames_without_changing_what_follows(tmp_path):
    path = encoded_video(tmp_path / "v.mp4", 10)
    with VideoFileSource(str(path), 0) as src:
        assert src.skip() and src.skip()
        f = src.read()
    assert f.index == 2 and frame_numbers([f.image], 10) == [2]
