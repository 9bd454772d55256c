"""Video files read with PyAV (the FFmpeg that also writes our videos), as RGB frames.

Decoding straight to RGB gives MediaPipe its input in one conversion (OpenCV would decode to
BGR and the pose estimator convert again). The demuxed packets can also be handed on
unchanged (``packet_sink``), so recording a file copies its video stream into the session
instead of encoding it again (`capture.video.StreamCopy`).

Colours: PyAV converts with the matrix the stream is tagged with; OpenCV's reader always uses
BT.601. Untagged and BT.601 streams give identical pixels (tested); a BT.709-tagged one (the
pose2sim demo's cam02) differs by about one level on average, up to 21, and MediaPipe's
landmarks on it differ accordingly.

Media times follow OpenCV's convention: presentation time minus the stream's start time, so
the first frame of a file is at 0 s; ``time_offset_s`` is added (a session's
``video_start_s`` when re-reading its ``camN.mp4``).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

from iaso.errors import InputFileError
from iaso.sources import FrameSource

log = logging.getLogger(__name__)


class VideoFileSource(FrameSource):
    """A video file; frames carry their media time plus ``time_offset_s``."""

    kind = "video"
    channels = "rgb"

    def __init__(self, spec: str, camera: int, clock=time.monotonic, time_offset_s: float = 0.0):
        super().__init__(spec, camera, clock)
        self.time_offset_s = time_offset_s
        #: Called with each demuxed packet of the video stream, in file order, before it
        #: is decoded (see `capture.video.StreamCopy`); None: packets are only decoded.
        self.packet_sink: Callable[[object], None] | None = None
        self.stream = None
        self._container = None
        self._frames: Iterator | None = None

    def open(self) -> None:
        import av

        path = Path(self.spec)
        if not path.is_file():
            raise InputFileError(f"{path}: video file not found")
        try:
            container = av.open(str(path))
        except (av.FFmpegError, OSError, UnicodeDecodeError) as err:
            raise InputFileError(f"{path}: cannot be decoded as video") from err
        if not container.streams.video:
            container.close()
            raise InputFileError(f"{path}: cannot be decoded as video (no video stream)")
        stream = container.streams.video[0]
        if not stream.codec_context.width or not stream.codec_context.height:
            container.close()
            raise InputFileError(f"{path}: cannot be decoded as video (no frame size)")
        # One decoding thread per file: the cores are busy with pose estimation, and FFmpeg's
        # frame threads would only compete with it.
        stream.thread_type = "NONE"
        stream.codec_context.thread_count = 1
        self.size = (stream.codec_context.width, stream.codec_context.height)
        rate = stream.guessed_rate or stream.average_rate  # nominal first, as OpenCV
        self.fps = float(rate) if rate and 0 < float(rate) < 1000 else 30.0
        self.frame_count = int(stream.frames) or None
        self.stream, self._container = stream, container
        self._start = stream.start_time or 0
        self._frames = self._decode()

    @property
    def copyable(self) -> bool:
        """True when the video stream can be copied into an MP4 session file as it is."""
        return self.stream is not None and self.stream.codec_context.name in {
            "h264", "hevc", "mpeg4", "av1", "vp9"}

    def close(self) -> None:
        if self._container is not None:
            self._container.close()
            self._container = None
        self._frames = None

    def _decode(self) -> Iterator:
        import av

        stream = self.stream
        try:
            for packet in self._container.demux(stream):
                frames = stream.decode(packet)  # the last, empty packet flushes the decoder
                sink = self.packet_sink
                if sink is not None and packet.size:
                    sink(packet)  # after decoding: muxing takes the packet's data
                yield from frames
        except (av.FFmpegError, EOFError) as err:
            # A damaged or truncated tail (e.g. a recording cut by a crash) ends the stream
            # where the readable frames end, as OpenCV does.
            log.warning("%s: video ends early after frame %d (%s)", self.spec, self._index, err)

    def _grab(self):
        frame = next(self._frames, None)
        if frame is None:
            return None
        if (frame.width, frame.height) != self.size:
            raise InputFileError(
                f"{self.spec}: frame {self._index} is {frame.width}x{frame.height}, "
                f"expected {self.size[0]}x{self.size[1]} like the first frames"
            )
        image = frame.to_ndarray(format="rgb24")
        if frame.pts is None:
            return image, self._index / self.fps + self.time_offset_s
        return image, float((frame.pts - self._start) * frame.time_base) + self.time_offset_s


def frames_rgb(path: Path) -> list[np.ndarray]:
    """Every frame of a video file, decoded as the pipeline decodes it (RGB, contiguous)."""
    with VideoFileSource(str(path), 0) as src:
        out = []
        while (frame := src.read()) is not None:
            out.append(frame.image)
        return out
