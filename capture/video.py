"""Crash-safe H.264 video: PyAV (bundled FFmpeg + x264) writing fragmented MP4.

``frag_keyframe+empty_moov`` puts the index in each fragment instead of at the end; a
keyframe every second and ``frag_duration`` close a fragment at least every 0.25 s, so a
file whose writer was killed (``kill -9``) still plays up to its last second. OpenCV's own
mp4v writer leaves a file with no index (unreadable) in that case. Presentation times are
the frames' session times (1/90000 s).
"""

from __future__ import annotations

import logging
import threading
from fractions import Fraction
from pathlib import Path

import numpy as np
import numpy.typing as npt

from iaso.errors import RecordingError

log = logging.getLogger(__name__)
CONTAINER_OPTIONS = {
    "movflags": "frag_keyframe+empty_moov+default_base_moof",
    "frag_duration": "250000",  # also close a fragment every 0.25 s between keyframes
    "flush_packets": "1",
}
TIME_BASE = Fraction(1, 90000)  # the MPEG clock: exact for 30, 60, 25, 50 fps
#: Quality of a video file's frames encoded again (when its stream cannot be copied): near
#: the source's, since ``iaso process`` estimates the pose on them again.
FILE_CRF = 18


class VideoWriter:
    """Write BGR (or RGB) frames of one size to ``path`` (use as a context manager).

    fps is the nominal rate (sets the keyframe interval); each frame's own time stamp, in
    seconds, becomes its presentation time, so dropped frames leave real gaps.
    """

    def __init__(self, path: Path, size: tuple[int, int], fps: float, *, crf: int = 23,
                 preset: str = "ultrafast", threads: int = 1):
        import av

        self.path = Path(path)
        w, h = size
        # yuv420p needs even sizes; an odd last row/column is cropped (and said once).
        self._crop = (w - w % 2, h - h % 2)
        if self._crop != (w, h):
            log.warning("%s: %dx%d is odd-sized, writing %dx%d", self.path, w, h, *self._crop)
        try:
            self._container = av.open(str(self.path), mode="w", format="mp4",
                                      options=CONTAINER_OPTIONS)
        except (OSError, av.FFmpegError) as err:
            raise RecordingError(f"{self.path}: cannot create video ({err})") from err
        # Keyframes are forced each second of *time* (frames may arrive slower than fps);
        # the encoder's own interval is only a backstop.
        gop = max(1, 10 * round(fps))
        stream = self._container.add_stream("libx264", rate=max(1, round(fps)))
        stream.width, stream.height = self._crop
        stream.pix_fmt = "yuv420p"
        stream.time_base = TIME_BASE
        stream.codec_context.time_base = TIME_BASE
        stream.options = {"crf": str(crf), "preset": preset, "g": str(gop),
                          "sc_threshold": "0", "threads": str(threads)}
        self._stream = stream
        self._last_pts = -1
        self._last_key: int | None = None
        self.keyframe_interval = round(1 / TIME_BASE)  # one second, in TIME_BASE units
        self.frames = 0

    def write(self, image: npt.NDArray[np.uint8], time_s: float, channels: str = "bgr") -> None:
        import av

        w, h = self._crop
        frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(image[:h, :w]),
                                           format=f"{channels}24")
        pts = max(round(time_s / TIME_BASE), self._last_pts + 1)
        frame.pts = pts
        frame.time_base = TIME_BASE
        if self._last_key is None or pts - self._last_key >= self.keyframe_interval:
            frame.pict_type = av.video.frame.PictureType.I
            self._last_key = pts
        self._last_pts = pts
        try:
            for packet in self._stream.encode(frame):
                self._container.mux(packet)
        except (OSError, av.FFmpegError) as err:
            raise RecordingError(f"{self.path}: video write failed ({err})") from err
        self.frames += 1

    def close(self) -> None:
        import av

        if self._container is None:
            return
        try:
            for packet in self._stream.encode(None):
                self._container.mux(packet)
        except (OSError, av.FFmpegError) as err:
            raise RecordingError(f"{self.path}: video write failed ({err})") from err
        finally:
            self._container.close()
            self._container = None

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class StreamCopy:
    """Copy a video file's compressed stream into ``path`` unchanged (no decoding, no
    encoding): the session's ``camN.mp4`` of a take recorded from a file, written as crash-safe
    as `VideoWriter`'s. ``write`` takes the source's packets in file order; the copy keeps the
    source's frames, time stamps and keyframes."""

    def __init__(self, path: Path, template) -> None:
        import av

        self.path = Path(path)
        try:
            self._container = av.open(str(self.path), mode="w", format="mp4",
                                      options=CONTAINER_OPTIONS)
            self._stream = self._container.add_stream_from_template(template)
        except (OSError, av.FFmpegError, ValueError) as err:
            raise RecordingError(f"{self.path}: cannot create video ({err})") from err
        self.packets = 0
        self._lock = threading.Lock()  # written by a pose worker, closed by the pipeline

    def write(self, packet) -> None:
        import av

        with self._lock:
            if self._container is None:
                return
            packet.stream = self._stream
            try:
                self._container.mux(packet)
            except (OSError, av.FFmpegError) as err:
                raise RecordingError(f"{self.path}: video write failed ({err})") from err
            self.packets += 1

    def close(self) -> None:
        import av

        with self._lock:
            if self._container is None:
                return
            try:
                self._container.close()
            except (OSError, av.FFmpegError) as err:
                raise RecordingError(f"{self.path}: video write failed ({err})") from err
            finally:
                self._container = None


def encode_frames(spec: str, path: Path, n_frames: int, fps: float, *,
                  time_offset_s: float = 0.0) -> float | None:
    """Encode the first ``n_frames`` frames of video file ``spec``, as `iaso.videofile` reads
    them (same frames, same times plus ``time_offset_s``), into ``path`` (replaced once
    complete). Returns the first frame's time (the session's ``video_start_s``), None when
    there were no frames."""
    import os

    from iaso.videofile import VideoFileSource

    tmp = path.with_name(path.stem + ".encoding" + path.suffix)
    first_s = None
    with VideoFileSource(spec, 0, time_offset_s=time_offset_s) as src, \
            VideoWriter(tmp, src.size, fps, crf=FILE_CRF) as writer:
        while src.frames_read < n_frames and (frame := src.read()) is not None:
            first_s = frame.time_s if first_s is None else first_s
            writer.write(frame.image, frame.time_s, frame.channels)
    try:
        os.replace(tmp, path)
    except OSError as err:
        raise RecordingError(f"{path}: cannot write ({err.strerror})") from err
    return first_s
