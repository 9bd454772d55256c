"""A take recorded from a video file: the session's ``camN.mp4`` decodes to exactly the frames,
order and times its rows index, for every kind of file. Its stream is copied where a copy is
exact, encoded again where not (edit lists, rotation, no keyframe first, damage) and when the
take is cut short."""

from __future__ import annotations

import numpy as np

from capture.pipeline import Pipeline, PipelineSettings
from iaso import csvio
from iaso.session import read_session_info
from iaso.videofile import VideoFileSource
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


def _record(tmp_path, video, **settings):
    out = tmp_path / f"take{len(list(tmp_path.iterdir()))}"
    Pipeline([str(video)], folder=out, settings=PipelineSettings(classify=False, **settings)).run()
    return out


def test_recording_a_whole_file_copies_its_stream(tmp_path):
    src = striped_video(tmp_path / "v.mp4")
    out = _record(tmp_path, src)
    # A copy is exact: the session's frames are the source's, pixel for pixel, at its times.
    # (Encoding them again would change pixels of the noisy half.)
    copied, original = opencv_frames(out / "cam0.mp4"), opencv_frames(src)
    assert len(copied) == len(original) == len(TIMES)
    for a, b in zip(copied, original, strict=True):
        np.testing.assert_array_equal(a, b)
    info = read_session_info(out)
    with VideoFileSource(str(out / "cam0.mp4"), 0,
                         time_offset_s=info.sources[0].video_start_s) as again:
        times = []
        while (f := again.read()) is not None:
            times.append(f.time_s)
    np.testing.assert_allclose(times, TIMES, atol=1e-4)


def test_a_take_cut_short_encodes_exactly_its_frames(tmp_path):
    src = striped_video(tmp_path / "v.mp4")
    out = _record(tmp_path, src, max_frames=3)
    copied = opencv_frames(out / "cam0.mp4")
    assert len(copied) == 3
    first = opencv_frames(src)[:3]
    noisy = [np.abs(a.astype(int) - b).mean() for a, b in zip(copied, first, strict=True)]
    assert 0 < max(noisy) < 20  # encoded again: close to the source, not identical


def test_a_take_ends_when_the_slower_file_ends_last(tmp_path):
    """Frames of the longer file waiting for a partner are decided when the other file ends
    (the pipeline used to wait for ever when that end came last)."""
    import threading

    # the shorter take (in time) is the slower one to estimate: it ends last
    short = striped_video(tmp_path / "short.mp4", [k / 30 for k in range(12)], size=(1280, 960))
    long = striped_video(tmp_path / "long.mp4", [k / 30 for k in range(24)], size=(64, 48))
    for attempt in range(3):
        out = tmp_path / f"take{attempt}"
        pipe = Pipeline([str(long), str(short)], folder=out,
                        settings=PipelineSettings(classify=False, write_video=False))
        runner = threading.Thread(target=pipe.run, daemon=True)
        runner.start()
        runner.join(timeout=60)
        assert not runner.is_alive(), "the take did not end"
        info = read_session_info(out)
        assert [s.frames for s in info.sources] == [24, 12] and info.frames_3d == 24


def _mean_difference(images, others) -> float:
    """The largest mean absolute difference (levels) of two lists of pictures, pair by pair."""
    return max(float(np.abs(a.astype(int) - b).mean())
               for a, b in zip(images, others, strict=True))


def _session_matches_source(out, source, n: int, rotation_deg: int = 0):
    """The session video, read by the project's reader and by OpenCV (the replay's), shows
    the frames the source's reader delivered, in order, at the times of the rows that index
    them; returns how the session holds it."""
    info = read_session_info(out)
    src_images, src_times, _ = read_all(source)
    images, times, _ = read_all(out / "cam0.mp4", info.sources[0].video_start_s)
    assert len(images) == len(src_images) == len(opencv_frames(out / "cam0.mp4"))
    want = frame_numbers(src_images, n, rotation_deg=rotation_deg)
    assert frame_numbers(images, n, rotation_deg=rotation_deg) == want
    assert frame_numbers([im[:, :, ::-1] for im in opencv_frames(out / "cam0.mp4")], n,
                         rotation_deg=rotation_deg) == want
    # content: the same picture (pure noise, the hardest to encode, is a few levels off)
    assert _mean_difference(images, src_images) < 8
    np.testing.assert_allclose(times, src_times, atol=1e-4)
    rows = csvio.read_pose2d(out / "pose2d_cam0.csv")
    assert list(rows.frame) == list(range(len(images)))  # row k names frame k, at its time
    np.testing.assert_allclose(rows.time_s, times[rows.frame], atol=1e-4)
    return info.sources[0]


def test_a_phone_video_with_an_edit_list_gives_a_session_video_of_its_shown_frames(tmp_path):
    """pts -10 ... 89 with an edit list: 90 frames shown. The session video used to hold all
    100 coded frames beside 90 rows, so the replay and `iaso process` ran 10 frames early."""
    phone = encoded_video(tmp_path / "phone.mp4", 100, first_pts=-10,
                          options={"use_editlist": "1"})
    cam = _session_matches_source(_record(tmp_path, phone), phone, 100)
    assert cam.video == "encoded" and cam.frames == 90 and cam.frames_lost == 0


def test_b_frames_and_variable_frame_rate_are_copied_exactly(tmp_path):
    times_s = np.cumsum(np.random.default_rng(1).uniform(0.01, 0.06, 60))
    times_s -= times_s[0]
    for source in (encoded_video(tmp_path / "b.mp4", 60, bframes=3),
                   encoded_video(tmp_path / "vfr.mp4", 60, bframes=2, times_s=times_s)):
        out = _record(tmp_path, source)
        cam = _session_matches_source(out, source, 60)
        assert cam.video == "copy"
        images, _, _ = read_all(out / "cam0.mp4")
        for a, b in zip(images, read_all(source)[0], strict=True):  # a copy: pixel for pixel
            np.testing.assert_array_equal(a, b)


def test_a_portrait_phone_video_is_recorded_upright(tmp_path):
    portrait = encoded_video(tmp_path / "portrait.mp4", 20, rotation_deg=90)
    out = _record(tmp_path, portrait)
    cam = _session_matches_source(out, portrait, 20, rotation_deg=90)
    assert cam.video == "encoded" and (cam.width, cam.height) == (48, 64)


def test_a_stream_not_starting_on_a_keyframe_is_recorded_from_its_first_keyframe(tmp_path):
    cut = remuxed(encoded_video(tmp_path / "whole.mp4", 90, gop=30), tmp_path / "cut.mp4",
                  skip_packets=7)
    cam = _session_matches_source(_record(tmp_path, cut), cut, 90)
    assert cam.video == "encoded" and cam.frames == 60 and cam.frames_lost == 23


def test_a_damaged_file_is_read_past_its_damage_and_recorded_as_read(tmp_path):
    """A fifth of the file's bytes replaced by noise: the take used to end at the damage with
    exit 0 and one warning; it now goes on after it, and says how many frames were lost."""
    bad = damaged(encoded_video(tmp_path / "whole.mp4", 300, bframes=2), tmp_path / "bad.mp4")
    out = _record(tmp_path, bad)
    info = read_session_info(out)
    cam = info.sources[0]
    assert cam.video == "encoded"  # the copy would carry the damage to other players
    images, times, _ = read_all(out / "cam0.mp4", cam.video_start_s)
    src_images, src_times, src = read_all(bad)
    assert 200 < len(images) == len(src_images) == cam.frames and cam.frames_lost == \
        src.frames_lost == 300 - len(images)
    np.testing.assert_allclose(times, src_times, atol=1e-4)
    assert len(opencv_frames(out / "cam0.mp4")) == len(images)
    assert _mean_difference(images, src_images) < 8
