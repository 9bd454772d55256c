"""Crash-safe recording of a take into a session folder (see `iaso.session`).

Everything is written as it arrives: CSV rows are flushed at least twice a second, video is
fragmented MP4 with a keyframe each second, and ``session.json`` is rewritten atomically every
few seconds with the running counts. A ``kill -9`` therefore leaves CSVs that parse, videos
that play up to about the last second, and a description saying ``"recording"``.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from capture.video import FILE_CRF, StreamCopy, VideoWriter, encode_frames
from iaso import csvio
from iaso.errors import RecordingError, UsageError
from iaso.session import (
    POSE3D_FILE,
    SESSION_FILE,
    SessionInfo,
    pose2d_name,
    video_name,
    write_session_info,
)

log = logging.getLogger(__name__)
_INFO_INTERVAL_S = 2.0


def prepare_folder(folder: Path, *, overwrite: bool = False) -> Path:
    """Create the session folder; refuse to mix two takes in one folder."""
    folder = Path(folder)
    if (folder / SESSION_FILE).exists() and not overwrite:
        raise UsageError(f"{folder}: already holds a session; choose another --out "
                             "or pass --overwrite")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / ".write-test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as err:
        raise RecordingError(f"{folder}: output folder is not writable ({err.strerror})") from err
    return folder


class _VideoThread(threading.Thread):
    """Encodes one camera's frames off the pipeline's threads; keeps the first error.

    Its queue is short on purpose: a slow encoder then slows the take (a live camera drops
    frames upstream) instead of piling up frames that a crash would lose."""

    def __init__(self, writer: VideoWriter, maxsize: int):
        super().__init__(name=f"video-{writer.path.stem}", daemon=True)
        self.writer = writer
        self.q: queue.Queue = queue.Queue(maxsize=maxsize)
        self.error: RecordingError | None = None

    def run(self) -> None:
        while True:
            item = self.q.get()
            if item is None:
                break
            if self.error is None:
                try:
                    self.writer.write(*item)
                except RecordingError as err:
                    self.error = err
        try:
            self.writer.close()
        except RecordingError as err:
            self.error = self.error or err


@dataclass
class RecorderOptions:
    write_video: bool = True
    extra_columns: tuple[str, ...] = ()
    #: Cameras whose source is a video file read whole: their ``camN.mp4`` is a copy of the
    #: file's compressed stream (`capture.video.StreamCopy`) fed by the source's demuxer,
    #: instead of its decoded frames encoded again, when the copy decodes to exactly the
    #: frames read (`iaso.videofile.VideoFileSource.copy_refusal`; else they are encoded).
    #: Camera -> `VideoFileSource`.
    copy_sources: dict = field(default_factory=dict)


class SessionRecorder:
    """Writes one take. ``add_frame`` per camera frame, ``add_pose3d`` per synchronised instant,
    ``close`` at the end (also on errors: what was written stays readable)."""

    def __init__(self, folder: Path, info: SessionInfo, sizes: list[tuple[int, int]],
                 fps: list[float], options: RecorderOptions | None = None):
        self.folder = Path(folder)
        self.info = info
        self.options = options or RecorderOptions()
        self._last_info = 0.0
        self._video: dict[int, _VideoThread] = {}
        self._copies: dict[int, StreamCopy] = {}
        self._pose2d: list[csvio.CsvWriter] = []
        self._pose2d_rows = [0] * len(sizes)
        write_session_info(self.folder, info)
        try:
            for cam, (size, rate) in enumerate(zip(sizes, fps, strict=True)):
                self._pose2d.append(csvio.CsvWriter(self.folder / pose2d_name(cam),
                                                    csvio.pose2d_columns()))
                if self.options.write_video:
                    self._open_video(cam, size, rate)
            self._pose3d = csvio.CsvWriter(self.folder / POSE3D_FILE,
                                           csvio.pose3d_columns(self.options.extra_columns))
            if self._copies:
                write_session_info(self.folder, info)  # with the copies' video_start_s
        except RecordingError:
            self._close_files()
            raise

    def _open_video(self, cam: int, size: tuple[int, int], rate: float) -> None:
        source = self.options.copy_sources.get(cam)
        crf = None
        if source is not None:
            refusal = source.copy_refusal()
            if refusal is None:
                copy = StreamCopy(self.folder / video_name(cam), source.stream)
                source.packet_sink = copy.write
                self._copies[cam] = copy
                # the copy starts with the file's first frame, at the file's media time 0
                self.info.sources[cam].video_start_s = float(source.time_offset_s)
                self.info.sources[cam].video = "copy"
                return
            log.info("%s: its frames are encoded into %s, not copied: %s", source.spec,
                     video_name(cam), refusal)
            crf = FILE_CRF
        vt = _VideoThread(VideoWriter(self.folder / video_name(cam), size, rate,
                                      **({} if crf is None else {"crf": crf})), maxsize=2)
        self.info.sources[cam].video = "encoded"
        vt.start()
        self._video[cam] = vt

    def add_frame(self, cam: int, image: np.ndarray, time_s: float, keypoints: np.ndarray,
                  stop: threading.Event | None = None, channels: str = "bgr",
                  index: int | None = None) -> int:
        """Record one camera frame and its 2D landmarks; returns its row in ``camN.mp4``.

        ``index`` is the frame's number in its source: a copied video holds every frame of
        the file, estimated or dropped, so the ``pose2d`` row names that frame; an encoded
        video holds the frames given here, one row each."""
        copied = cam in self._copies
        row = index if copied and index is not None else self._pose2d_rows[cam]
        if self._pose2d_rows[cam] == 0 and not copied:
            # say at once where the video's time line starts (see SourceInfo)
            self.info.sources[cam].video_start_s = float(time_s)
            write_session_info(self.folder, self.info)
        self._pose2d[cam].write(csvio.pose2d_row(row, time_s, keypoints))
        self._pose2d_rows[cam] += 1
        vt = self._video.get(cam)
        if vt is not None:
            if vt.error is not None:
                raise vt.error
            while True:
                try:
                    vt.q.put((image, time_s, channels), timeout=0.1)
                    break
                except queue.Full:
                    if stop is not None and stop.is_set():
                        break
        return row

    def add_pose3d(self, frame: int, time_s: float, unix_time: float, points: np.ndarray,
                   err_px: np.ndarray, ncams: np.ndarray, extra: tuple[str, ...] = ()) -> None:
        self._pose3d.write(csvio.pose3d_row(frame, time_s, unix_time, points, err_px, ncams,
                                            extra))
        now = time.monotonic()
        if now - self._last_info >= _INFO_INTERVAL_S:
            self._last_info = now
            self.info.frames_3d = self._pose3d.rows
            for cam, src in enumerate(self.info.sources):
                src.frames = self._pose2d_rows[cam]
            write_session_info(self.folder, self.info)

    def _close_files(self) -> list[RecordingError]:
        errors: list[RecordingError] = []
        for vt in self._video.values():
            vt.q.put(None)
        for vt in self._video.values():
            vt.join()
            if vt.error is not None:
                errors.append(vt.error)
        for cam, copy in self._copies.items():
            try:
                copy.close()
                self._encode_repaired(cam)
            except RecordingError as err:
                errors.append(err)
        for w in [*self._pose2d, getattr(self, "_pose3d", None)]:
            if w is None:
                continue
            try:
                w.close()
            except (RecordingError, OSError) as err:
                errors.append(err if isinstance(err, RecordingError) else RecordingError(str(err)))
        return errors

    def _encode_repaired(self, cam: int) -> None:
        """A copied file that turned out damaged (frames the reader skipped or dropped):
        its copy would show them, so ``camN.mp4`` is made again from the frames read, as
        they were read (the decoder is deterministic), one clean stream every player
        decodes alike."""
        source = self.options.copy_sources[cam]
        if not source.frames_lost:
            return
        log.warning("%s: %d frames could not be read (damaged file); writing %s again from "
                    "the %d that were", source.spec, source.frames_lost, video_name(cam),
                    source.frames_read)
        path = self.folder / video_name(cam)
        first_s = encode_frames(source.spec, path, source.frames_read, source.fps,
                                time_offset_s=source.time_offset_s)
        if first_s is not None:
            self.info.sources[cam].video_start_s = first_s
        self.info.sources[cam].video = "encoded"

    def close(self, status: str) -> None:
        """Finish every file, then write the final ``session.json``; raises the first write
        error after everything that could be closed is closed."""
        errors = self._close_files()
        self.info.status = status if not errors else "failed"
        self.info.frames_3d = self._pose3d.rows
        for cam, src in enumerate(self.info.sources):
            src.frames = self._pose2d_rows[cam]
        for cam, source in self.options.copy_sources.items():
            self.info.sources[cam].frames_lost = source.frames_lost
        try:
            write_session_info(self.folder, self.info)
        except RecordingError as err:
            errors.append(err)
        if errors:
            raise errors[0]
