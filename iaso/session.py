"""The session folder: ``session.json`` plus per-camera video and CSV files.

Layout (N = 0, 1, ... in the order of the ``--source`` flags)::

    session.json        metadata (see `SessionInfo`)
    camN.mp4            raw frames, H.264 in fragmented MP4 (playable after a crash)
    pose2d_camN.csv     2D landmarks per frame of camN.mp4
    pose3d.csv          3D landmarks per synchronised frame
    angles.csv          joint angles per pose3d.csv row (`kinematics`, docs/angles.md)
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import sys
from dataclasses import asdict, dataclass, field
from datetime import datetime, timezone
from enum import Enum
from pathlib import Path
from typing import Any

from iaso import __version__, lock
from iaso.errors import InputFileError, RecordingError
from iaso.privacy import Access, access_from_environment

log = logging.getLogger(__name__)

SESSION_FILE = "session.json"
POSE3D_FILE = "pose3d.csv"
UP_AXES = ("+x", "-x", "+y", "-y", "+z", "-z")
#: Up axis of MediaPipe world landmarks (y points down in the image): the world frame of a
#: single-camera take.
WORLD_LANDMARKS_UP_AXIS = "-y"


class SessionStatus(str, Enum):
    """The one place a session's ``status`` values are named (``session.json``).

    ``recording`` while a take writes; ``complete`` when its sources ended; ``stopped`` when
    the user or a limit ended it (Ctrl-C, ``--max-frames``, ``--duration``); ``failed`` when
    an error ended it (the reason is recorded beside it); ``interrupted`` when a session was
    found still ``recording`` with no live writer (killed, power lost).
    """

    RECORDING = "recording"
    COMPLETE = "complete"
    STOPPED = "stopped"
    FAILED = "failed"
    INTERRUPTED = "interrupted"

    def __str__(self) -> str:
        return self.value

    @classmethod
    def parse(cls, text: str, where: str = SESSION_FILE) -> SessionStatus:
        """The status written as ``text`` (also the ``complete (stopped ...)`` of older
        versions, which meant stopped); `InputFileError` for anything else."""
        try:
            return cls(text)
        except ValueError:
            if str(text).startswith("complete (stopped"):
                return cls.STOPPED
            raise InputFileError(f"{where}: status must be one of "
                                 f"{', '.join(s.value for s in cls)}, got {text!r}") from None


#: ``status_reason`` of a take stopped on request (Ctrl-C, SIGTERM, the app's stop button).
STOPPED_ON_REQUEST = "stopped on request (Ctrl-C, a stop signal or the app's stop button)"


def failure_reason(err: BaseException) -> str:
    """``status_reason`` of a take ``err`` ended: the project's own one-line message, or the
    exception's type and text for anything else (a bug)."""
    from iaso.errors import IasoError

    if isinstance(err, IasoError):
        return str(err)
    return f"{type(err).__name__}: {err} (an internal error)"


def video_name(cam: int) -> str:
    return f"cam{cam}.mp4"


def pose2d_name(cam: int) -> str:
    return f"pose2d_cam{cam}.csv"


@dataclass
class SourceInfo:
    """One camera of a session, in ``--source`` order."""

    index: int
    name: str
    kind: str  # "device" | "video" | "images"
    spec: str
    fps: float
    width: int
    height: int
    frames: int = 0
    drops: int = 0
    unpaired: int = 0
    #: Session time of the first frame of ``camN.mp4``: MP4 players start a video at 0, so
    #: frame k of the file is at ``video_start_s + its time in the file``.
    video_start_s: float = 0.0
    #: How ``camN.mp4`` holds the frames: "copy" (a video file's stream, unchanged),
    #: "encoded" (the frames read, encoded as H.264) or "" (no video written).
    video: str = ""
    #: Frames of the source that could not be read (a damaged video file's).
    frames_lost: int = 0


@dataclass
class SessionInfo:
    """Contents of ``session.json``.

    ``world_frame`` says what the 3D coordinates are relative to; ``up_axis`` is one of
    `UP_AXES` (``"+z"`` wherever a calibration defines the floor).
    """

    sources: list[SourceInfo]
    mode: str  # "multi" (calibrated triangulation) | "single" (MediaPipe world landmarks)
    world_frame: str
    up_axis: str
    start_unix: float
    start_iso: str
    software: dict[str, str] = field(
        default_factory=lambda: {"name": "iaso-mocap", "version": __version__}
    )
    calibration: dict[str, Any] | None = None
    calibration_file: str | None = None
    status: str = SessionStatus.RECORDING.value  # a `SessionStatus` value
    #: Why the take ended so: what failed, what stopped it, how it was found interrupted.
    status_reason: str = ""
    frames_3d: int = 0
    duration_s: float = 0.0
    settings: dict[str, Any] = field(default_factory=dict)
    quality: dict[str, Any] = field(default_factory=dict)
    #: What the take's 3D cannot be trusted for, one sentence each (e.g. a single-camera
    #: take whose floor was not found); shown by ``iaso tug``'s report and the app.
    warnings: list[str] = field(default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any], *, where: str = SESSION_FILE) -> SessionInfo:
        try:
            sources = [SourceInfo(**s) for s in data["sources"]]
            known = {f for f in cls.__dataclass_fields__ if f != "sources"}
            kwargs = {k: v for k, v in data.items() if k in known}
            info = cls(sources=sources, **kwargs)
        except (KeyError, TypeError) as err:
            raise InputFileError(f"{where}: not a session description ({err})") from err
        if info.up_axis not in UP_AXES:
            raise InputFileError(
                f"{where}: up_axis must be one of {', '.join(UP_AXES)}, got {info.up_axis!r}"
            )
        info.status = SessionStatus.parse(info.status, where).value
        return info


def write_session_info(folder: Path, info: SessionInfo, access: Access | None = None) -> None:
    """Write ``session.json`` atomically (temporary file, flushed to the disk, then renamed),
    so a crash or power loss never leaves a half-written description, and no temporary file
    stays behind when the write fails (a full disk). The file gets ``access``'s mode
    (`iaso.privacy`; default: from the environment)."""
    folder = Path(folder)
    access = access or access_from_environment()
    tmp = folder / (SESSION_FILE + ".tmp")
    data = (json.dumps(info.to_dict(), indent=2, allow_nan=False) + "\n").encode()
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, access.file_mode)
        try:
            os.fchmod(fd, access.file_mode)
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view):]
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, folder / SESSION_FILE)
    except OSError as err:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)
        raise RecordingError(f"{folder / SESSION_FILE}: cannot write ({err.strerror})") from err


def read_session_info(folder: str | os.PathLike[str], *, mark: bool = True) -> SessionInfo:
    """Read ``session.json`` of a session folder; `InputFileError` if it is not a session.

    A session still ``recording`` whose lock no live writer holds (`iaso.lock`) was cut off
    (killed, crashed, power lost): it is said (a warning) and, with ``mark``, marked
    ``interrupted`` in ``session.json`` with how it was found, and a ``session.json.tmp``
    its writer left is removed."""
    folder = Path(folder)
    path = folder / SESSION_FILE
    if not folder.is_dir():
        raise InputFileError(f"{folder}: not a folder")
    if not path.is_file():
        raise InputFileError(f"{folder}: not a session folder (no {SESSION_FILE})")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise InputFileError(f"{path}: not valid JSON ({err})") from err
    info = SessionInfo.from_dict(data, where=str(path))
    if info.status == SessionStatus.RECORDING and lock.holder(folder) is None:
        _mark_interrupted(folder, info, mark)
    return info


def _mark_interrupted(folder: Path, info: SessionInfo, mark: bool) -> None:
    command = " ".join(["iaso", *sys.argv[1:2]]) if sys.argv and sys.argv[0] else "iaso"
    when = datetime.now(timezone.utc).isoformat(timespec="seconds")
    info.status = SessionStatus.INTERRUPTED.value
    info.status_reason = ("the take ended without closing its files (killed, crashed or power "
                          f"lost): found still recording with no writer by {command} at {when}")
    said = (f"{folder}: the take was interrupted (still 'recording', but nothing is writing "
            "it: killed, crashed or power lost); its files hold what was written until then")
    if not mark:
        log.warning("%s", said)
        return
    try:
        write_session_info(folder, info)
    except RecordingError as err:
        log.warning("%s; cannot mark it interrupted (%s)", said, err)
        return
    with contextlib.suppress(OSError):
        (folder / (SESSION_FILE + ".tmp")).unlink(missing_ok=True)
    log.warning("%s; marked interrupted", said)


def resolve_pose3d(path: str | os.PathLike[str]) -> tuple[Path, SessionInfo | None]:
    """Accept a session folder or a ``pose3d.csv``; return the CSV path and the session info
    when there is one (a bare CSV of another system has none)."""
    p = Path(path)
    if p.is_dir():
        info = read_session_info(p)
        csv_path = p / POSE3D_FILE
        if not csv_path.is_file():
            raise InputFileError(f"{p}: session has no {POSE3D_FILE}")
        return csv_path, info
    if not p.is_file():
        raise InputFileError(f"{p}: no such file or session folder")
    sib = p.parent / SESSION_FILE
    return p, (read_session_info(p.parent) if sib.is_file() else None)
