"""A take recorded from a video file: its stream copied into the session instead of encoded
again, and encoded when the take is cut short."""

from __future__ import annotations

import numpy as np

from capture.pipeline import Pipeline, PipelineSettings
from iaso.session import read_session_info
from iaso.videofile import VideoFileSource
from tests.videos import TIMES, opencv_frames, striped_video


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
