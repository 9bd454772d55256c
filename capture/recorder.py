"""Crash-safe recording of a take into a session folder (see `iaso.session`).

Everything is written as it arrives: CSV rows are flushed at least twice a second, video is
fragmented MP4 with a keyframe each second, and ``session.json`` is rewritten atomically every
few seconds with the running counts. A ``kill -9`` therefore leaves CSVs that parse, videos
that play up to about the last second, and a description saying ``"recording"`` with no
writer holding the folder's lock, which the next command to open it marks ``interrupted``.

One writer per folder (`iaso.lock`): a second take into it is refused while the first
writes; ``overwrite`` removes the old take's files first, so two takes never mix. The folder
and its files are private (`iaso.privacy`). A little disk space is set aside at the start
(`RESERVE_BYTES`) and given back at the end, so that a take that filled the disk can still
close its files and say ``failed`` and why.
"""

from __future__ import annotations

import contextlib
import logging
import os
import queue
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from capture.video import FILE_CRF, StreamCopy, VideoWriter, encode_frames
from iaso import csvio
from iaso.errors import RecordingError, UsageError
from iaso.lock import LOCK_FILE, SessionLock
from iaso.privacy import Access, access_from_environment, make_session_dir, secure_files
from iaso.session import (
    POSE3D_FILE,
    SESSION_FILE,
    SessionInfo,
    SessionStatus,
    pose2d_name,
    video_name,
    write_session_info,
)

log = logging.getLogger(__name__)
_INFO_INTERVAL_S = 2.0
RESERVE_FILE = "session.reserve"
RESERVE_BYTES = 256 << 10  # closing every file and the last session.json need far less


def prepare_folder(folder: Path, *, overwrite: bool = False,
                   access: Access | None = None) -> Path:
    """Create the (private) session folder, ready for a `SessionRecorder`.

    Refuses a folder another live take is writing (`iaso.lock`), and one already holding a
    session unless ``overwrite``: then every file of the old take is removed first, under
    the lock, so a new take never sits beside an old one's videos, CSVs or reports."""
    folder = make_session_dir(Path(folder), access)
    with SessionLock(folder):
        if (folder / SESSION_FILE).exists():
            if not overwrite:
                raise UsageError(f"{folder}: already holds a session; choose another "
                                 "--out or pass --overwrite")
            try:
                _remove_take(folder)
            except OSError as err:
                raise RecordingError(f"{folder}: cannot remove the old take "
                                     f"({err.strerror})") from err
    return folder


def _take_folder(folder: Path, access: Access) -> SessionLock:
    """The held lock of an empty, writable session folder (see `prepare_folder`)."""
    folder = make_session_dir(folder, access)
    held = SessionLock(folder).acquire()
    try:
        if (folder / SESSION_FILE).exists():  # written since `prepare_folder` looked
            raise UsageError(f"{folder}: already holds a session; choose another --out or "
                             "pass --overwrite")
        probe = folder / ".write-test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as err:
        held.release()
        raise RecordingError(f"{folder}: output folder is not writable ({err.strerror})") from err
    except (RecordingError, UsageError):
        held.release()
        raise
    return held


def _remove_take(folder: Path) -> None:
    """Everything in ``folder`` but its lock: the old take's files, whoever wrote them."""
    import shutil

    for entry in folder.iterdir():
        if entry.name == LOCK_FILE:
            continue
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry)
        else:
            entry.unlink()


class _VideoThread(threading.Thread):
    """Encodes one camera's frames off the pipeline's threads; keeps the first error.

    Its queue is short on purpose: a slow encoder then slows the take (a live camera drops
    frames upstream) instead of piling up frames that a crash would lose."""

    def __init__(self, writer: VideoWriter, maxsize: int):
        super().__init__(name=f"video-{writer.path.stem}", daemon=True)
        self.writer = writer
        self.q: queue.Queue = queue.Queue(maxsize=maxsize)
        self.error: Exception | None = None

    def run(self) -> None:
        while True:
            item = self.q.get()
            if item is None:
                break
            if self.error is None:
                try:
                    self.writer.write(*item)
                except Exception as err:  # any: kept, raised on the take's thread
                    self.error = err
        try:
            self.writer.close()
        except Exception as err:  # any: kept, raised on the take's thread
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
    """Writes one take into a folder `prepare_folder` made ready, holding its lock until
    ``close``. ``add_frame`` per camera frame, ``add_pose3d`` per synchronised instant,
    ``close`` at the end (also on errors: what was written stays readable)."""

    def __init__(self, folder: Path, info: SessionInfo, sizes: list[tuple[int, int]],
                 fps: list[float], options: RecorderOptions | None = None):
        self.folder = Path(folder)
        self.info = info
        self.options = options or RecorderOptions()
        self.access = access_from_environment()
        self._lock = _take_folder(self.folder, self.access)
        self._last_info = 0.0
        self._video: dict[int, _VideoThread] = {}
        self._copies: dict[int, StreamCopy] = {}
        self._pose2d: list[csvio.CsvWriter] = []
        self._pose2d_rows = [0] * len(sizes)
        try:
            self._reserve()
            write_session_info(self.folder, info, self.access)
        except RecordingError:
            self._release()
            raise
        try:
            for cam, (size, rate) in enumerate(zip(sizes, fps, strict=True)):
                self._pose2d.append(csvio.CsvWriter(self.folder / pose2d_name(cam),
                                                    csvio.pose2d_columns()))
                if self.options.write_video:
                    self._open_video(cam, size, rate)
            self._pose3d = csvio.CsvWriter(self.folder / POSE3D_FILE,
                                           csvio.pose3d_columns(self.options.extra_columns))
            if self._copies:
                write_session_info(self.folder, info, self.access)  # the copies' video_start_s
            secure_files(self._files(), self.access)
        except RecordingError:
            self._close_files()
            self._release()
            raise

    def _files(self) -> list[Path]:
        """The files this take writes (given the session's access at the end)."""
        n = len(self._pose2d_rows)
        return [self.folder / name for name in (
            SESSION_FILE, POSE3D_FILE, *(pose2d_name(c) for c in range(n)),
            *(video_name(c) for c in range(n)))]

    def _reserve(self) -> None:
        """Set `RESERVE_BYTES` of the disk aside for closing the take (see the module)."""
        try:
            fd = os.open(self.folder / RESERVE_FILE, os.O_WRONLY | os.O_CREAT | os.O_TRUNC,
                         self.access.file_mode)
            try:
                os.posix_fallocate(fd, 0, RESERVE_BYTES)
            finally:
                os.close(fd)
        except OSError as err:
            with contextlib.suppress(OSError):
                (self.folder / RESERVE_FILE).unlink()
            raise RecordingError(f"{self.folder}: no room to record ({err.strerror})") from err

    def _release(self) -> None:
        """Give the reserved space back and let go of the folder."""
        with contextlib.suppress(OSError):
            (self.folder / RESERVE_FILE).unlink(missing_ok=True)
        self._lock.release()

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
            write_session_info(self.folder, self.info, self.access)
        self._pose2d[cam].write(csvio.pose2d_row(row, time_s, keypoints))
        self._pose2d_rows[cam] += 1
        vt = self._video.get(cam)
        if vt is not None:
            while True:
                if vt.error is not None:
                    raise _as_recording_error(vt.error, vt.writer.path)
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
            write_session_info(self.folder, self.info, self.access)

    def _close_files(self) -> list[RecordingError]:
        errors: list[RecordingError] = []
        for vt in self._video.values():
            vt.q.put(None)
        for vt in self._video.values():
            vt.join()
            if vt.error is not None:
                errors.append(_as_recording_error(vt.error, vt.writer.path))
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

    def close(self, status: str | SessionStatus, reason: str = "") -> None:
        """Finish every file, then write the final ``session.json`` with ``status`` and its
        ``reason`` (`failed` with the first write error instead, if closing failed); raises
        that error after everything that could be closed is closed."""
        with contextlib.suppress(OSError):  # the space set aside is what closing needs
            (self.folder / RESERVE_FILE).unlink(missing_ok=True)
        errors = self._close_files()
        status = SessionStatus.parse(str(status))
        if errors and status != SessionStatus.FAILED:
            status, reason = SessionStatus.FAILED, str(errors[0])
        self.info.status, self.info.status_reason = status.value, reason
        self.info.frames_3d = self._pose3d.rows
        for cam, src in enumerate(self.info.sources):
            src.frames = self._pose2d_rows[cam]
        try:
            write_session_info(self.folder, self.info, self.access)
            secure_files(self._files(), self.access)
        except RecordingError as err:
            errors.append(err)
        finally:
            self._release()
        if errors:
            raise errors[0]


def _as_recording_error(err: Exception, path: Path) -> RecordingError:
    """A video thread's error as the `RecordingError` the take reports."""
    if isinstance(err, RecordingError):
        return err
    return RecordingError(f"{path}: video write failed ({type(err).__name__}: {err})")
