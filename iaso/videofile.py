"""Video files read with PyAV (the FFmpeg that also writes our videos), as RGB frames.

This is the one video reader of the project: capture, ``iaso process`` and calibration all
decode through it (`iaso.sources`), so they see the same pixels in the same channel order.
Decoding straight to RGB gives MediaPipe its input in one conversion. The demuxed packets can
also be handed on unchanged (``packet_sink``), so recording a file copies its video stream
into the session instead of encoding it again (`capture.video.StreamCopy`), when a copy
decodes to exactly the frames read here (`VideoFileSource.copy_refusal` says when not).

What a user sees is what is read:

- **Edit lists** (phones write them: the first coded frames are hidden, ``pts < 0``): the
  hidden frames are decoded as references but never delivered, as every player does.
- **Rotation metadata** (a portrait phone video coded landscape): frames are turned to the
  display orientation, and ``size`` is the displayed size.
- **B-frames, variable frame rate**: frames come in presentation order at their own times.
- **Damage**: a packet the decoder rejects is skipped and decoding goes on at the next one
  (a stream not starting on a keyframe loses the frames before its first keyframe the same
  way); a frame whose time does not increase is dropped. `frames_lost` counts both.

Colours: PyAV converts with the matrix the stream is tagged with; OpenCV's reader always uses
BT.601. Untagged and BT.601 streams give identical pixels (tested); a BT.709-tagged one (the
pose2sim demo's cam02) differs by about one level on average, up to 21.

Media times follow OpenCV's convention: presentation time minus the stream's start time, so
the first frame of a file is at 0 s; ``time_offset_s`` is added (a session's
``video_start_s`` when re-reading its ``camN.mp4``).
"""

from __future__ import annotations

import collections
import contextlib
import logging
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

from iaso.errors import InputFileError
from iaso.sources import FrameSource

log = logging.getLogger(__name__)
#: Codecs an MP4 session file can hold as they are.
COPYABLE_CODECS = frozenset({"h264", "hevc", "mpeg4", "av1", "vp9"})
#: Demuxer errors in a row after which a damaged file is taken to end there.
MAX_DEMUX_ERRORS = 32


class VideoFileSource(FrameSource):
    """A video file; frames carry their media time plus ``time_offset_s``."""

    kind = "video"
    channels = "rgb"

    def __init__(self, spec: str, camera: int, clock=time.monotonic, time_offset_s: float = 0.0):
        super().__init__(spec, camera, clock)
        self.time_offset_s = time_offset_s
        #: Called with each demuxed packet of the video stream, in file order, once it is
        #: decoded (see `capture.video.StreamCopy`); None: packets are only decoded.
        self.packet_sink: Callable[[object], None] | None = None
        self.stream = None
        #: Degrees the coded frames are turned (counter-clockwise) to be shown upright.
        self.rotation_deg = 0
        self.hidden_frames = 0  # coded frames an edit list hides (not lost: never shown)
        self._container = None
        self._packets: Iterator | None = None
        self._ready: collections.deque = collections.deque()  # decoded, not yet delivered
        self._unsunk: list = []  # packets decoded before ``packet_sink`` was set
        self._sent = 0  # packets given to the decoder (not hidden, not empty)
        self._decoded = 0  # frames the decoder gave back
        self._rejected = 0  # packets the decoder refused
        self._dropped = 0  # decoded frames dropped: their time does not increase
        self._last_pts: int | None = None
        self._demux_errors = 0
        self._ended = False
        self._refusal: str | None = "not open"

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
        rate = stream.guessed_rate or stream.average_rate  # nominal first, as OpenCV
        self.fps = float(rate) if rate and 0 < float(rate) < 1000 else 30.0
        self.stream, self._container = stream, container
        self._start = stream.start_time or 0
        self.hidden_frames = sum(1 for e in stream.index_entries if e.is_discard)
        self._packets = self._demux()
        first = self._next_decoded()  # the first picture says the displayed orientation
        if first is None:
            self.close()
            raise InputFileError(f"{path}: cannot be decoded as video (no frame decodes)")
        self._ready.appendleft(first)
        self.rotation_deg = round(first.rotation or 0) % 360
        w, h = stream.codec_context.width, stream.codec_context.height
        self.size = (h, w) if self.rotation_deg in (90, 270) else (w, h)
        self._coded_size = (first.width, first.height)
        frames = int(stream.frames) - self.hidden_frames
        self.frame_count = frames if frames > 0 else None
        self._refusal = self._copy_refusal()

    def copy_refusal(self) -> str | None:
        """Why a copy of this file's stream would not decode to exactly the frames read here
        (then the session encodes them instead); None when a copy is exact. Known once
        the file is open."""
        return self._refusal

    def _copy_refusal(self) -> str | None:
        stream = self.stream
        if stream.codec_context.name not in COPYABLE_CODECS:
            return f"its codec {stream.codec_context.name} is not copied into MP4"
        entries = stream.index_entries
        if len(entries) and not entries[0].is_keyframe:
            return "it does not start on a keyframe"
        if self.hidden_frames:
            return f"an edit list hides {self.hidden_frames} of its coded frames"
        if self.rotation_deg:
            return f"it is shown turned {self.rotation_deg} degrees (rotation metadata)"
        return None

    @property
    def frames_lost(self) -> int:
        """Frames of the file not delivered: rejected by the decoder (damage, no keyframe
        before them) or dropped because their time does not increase. Exact once the file
        is read to its end; while reading, the packets rejected so far."""
        if self._ended:
            return max(0, self._sent - self._decoded) + self._dropped
        return self._rejected + self._dropped

    @property
    def copyable(self) -> bool:
        """True when the video stream can be copied into an MP4 session file as it is."""
        return self.copy_refusal() is None

    def close(self) -> None:
        if self._container is not None:
            self._container.close()
            self._container = None
        self._packets = None
        self._ready.clear()
        self._unsunk = []

    def _demux(self) -> Iterator:
        """The stream's packets in file order; a damaged stretch the demuxer rejects is
        skipped (the demuxer resynchronises after it) until `MAX_DEMUX_ERRORS` in a row."""
        import av

        while True:
            try:
                for packet in self._container.demux(self.stream):
                    self._demux_errors = 0
                    yield packet
                return
            except (av.FFmpegError, EOFError) as err:
                self._demux_errors += 1
                if self._demux_errors >= MAX_DEMUX_ERRORS or isinstance(err, EOFError):
                    log.warning("%s: video ends early after frame %d (%s)", self.spec,
                                self._index, err)
                    return

    def _next_decoded(self):
        """The next frame out of the decoder (presentation order), or None at the end."""
        import av

        while not self._ready:
            if self._ended or self._packets is None:
                return None
            packet = next(self._packets, None)
            if packet is None:  # demuxer done: flush the decoder's delayed frames
                self._ended = True
                with contextlib.suppress(av.FFmpegError, EOFError):
                    self._ready.extend(self.stream.decode(None))
                self._decoded += len(self._ready)
                break
            if packet.size and not packet.is_discard:
                self._sent += 1
            try:
                frames = self.stream.decode(packet)
            except (av.FFmpegError, EOFError) as err:
                log.debug("%s: packet at %s rejected by the decoder (%s)", self.spec,
                          packet.pts, err)
                frames = []
                self._rejected += 1
            self._decoded += len(frames)
            if packet.size:
                self._sink(packet)  # after decoding: muxing takes the packet's data
            self._ready.extend(frames)
        return self._ready.popleft() if self._ready else None

    def _sink(self, packet) -> None:
        sink = self.packet_sink
        if sink is None:
            self._unsunk.append(packet)
            return
        if self._unsunk:
            held, self._unsunk = self._unsunk, []
            for p in held:
                sink(p)
        sink(packet)

    def _next_frame(self):
        """(decoded frame, its pts) of the next frame to deliver, or None at the end."""
        while True:
            frame = self._next_decoded()
            if frame is None:
                self._sink_held()
                return None
            pts = frame.pts if frame.pts is not None else frame.best_effort_timestamp
            if pts is not None and self._last_pts is not None and pts <= self._last_pts:
                self._dropped += 1  # its time does not increase: damaged time stamps
                log.debug("%s: frame at pts %d after %d dropped", self.spec, pts,
                          self._last_pts)
                continue
            if (frame.width, frame.height) != self._coded_size:
                raise InputFileError(
                    f"{self.spec}: frame {self._index} is {frame.width}x{frame.height}, "
                    f"expected {self._coded_size[0]}x{self._coded_size[1]} like the first "
                    "frames")
            if pts is not None:
                self._last_pts = pts
            return frame, pts

    def skip(self) -> bool:
        if self._next_frame() is None:
            return False
        self._index += 1
        return True

    def _grab(self):
        got = self._next_frame()
        if got is None:
            return None
        frame, pts = got
        turns = self.rotation_deg // 90

        def image() -> np.ndarray:  # converted only if someone looks (`Frame.pixels`)
            rgb = frame.to_ndarray(format="rgb24")
            return np.rot90(rgb, turns) if turns else rgb

        if pts is None:
            return image, self._index / self.fps + self.time_offset_s
        return image, float((pts - self._start) * frame.time_base) + self.time_offset_s

    def _sink_held(self) -> None:
        """At the end: packets still held for a sink set late reach it."""
        if self.packet_sink is not None and self._unsunk:
            held, self._unsunk = self._unsunk, []
            for p in held:
                self.packet_sink(p)


def frames_rgb(path: Path, limit: int | None = None) -> list[np.ndarray]:
    """Every frame of a video file (the first ``limit``), decoded as the pipeline decodes it
    (RGB, contiguous)."""
    with VideoFileSource(str(path), 0) as src:
        out = []
        while (limit is None or len(out) < limit) and (frame := src.read()) is not None:
            out.append(frame.image)
        return out
