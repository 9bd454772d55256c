"""``iaso export video --blur-faces``: a session's camera videos with the face hidden, for
sharing outside the clinic.

Each ``camN.mp4`` is decoded frame by frame (`iaso.videofile`, as capture reads it), the
tracked person's face hidden where ``pose2d_camN.csv`` puts it (`replay.faces`: frames
without face landmarks get a neighbour's box, or are hidden whole), and encoded as H.264 by
the recorder's writer (`capture.video.VideoWriter`, quality `capture.video.FILE_CRF`) with the
source frames' own times: the output has exactly the source's frames, in order, at their
times, so a row of the session's CSVs still names its frame. Files are private
(`iaso.privacy`) and written whole or not at all.
"""

from __future__ import annotations

import logging
import os
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from iaso import csvio
from iaso.errors import InputFileError, RecordingError, UsageError
from iaso.privacy import make_output_dir, output_file
from iaso.progress import Report, no_progress
from iaso.session import pose2d_name, read_session_info, video_name
from replay.faces import FaceTrack, hide

log = logging.getLogger(__name__)


def blurred_name(cam: int) -> str:
    return f"cam{cam}_faces_blurred.mp4"


@dataclass
class BlurredVideo:
    """One video written: its path, frames, and how each frame's face was found (counts of
    ``"face"``, ``"bridged"``, ``"held"``, ``"unknown"``: hidden whole)."""

    path: Path
    frames: int
    found: Counter = field(default_factory=Counter)

    def summary(self) -> str:
        parts = [f"{self.found[k]} {what}" for k, what in (
            ("face", "from their face landmarks"), ("bridged", "bridged between two faces"),
            ("held", "from a face nearby"), ("unknown", "hidden whole (no face known near)"))
            if self.found[k]]
        return f"{self.path}: {self.frames} frames, " + ", ".join(parts)


def export_blurred(session: str | os.PathLike[str], out_dir: str | os.PathLike[str], *,
                   cameras: list[int] | None = None,
                   progress: Report | None = None) -> list[BlurredVideo]:
    """Write ``cam{N}_faces_blurred.mp4`` into ``out_dir`` for each of ``cameras`` (default:
    every camera of the session).

    Raises
    ------
    InputFileError
        When ``session`` is not a session, or a camera's video or face landmarks are missing
        (nothing is written for any camera then).
    UsageError
        When a camera number is not one of the session's.
    """
    from iaso.videofile import VideoFileSource

    session = Path(session)
    info = read_session_info(session)
    n = len(info.sources)
    cams = list(range(n)) if cameras is None else cameras
    for c in cams:
        if not 0 <= c < n:
            raise UsageError(f"--camera {c}: {session} has cameras 0 to {n - 1}")
    tracks = {}
    for c in cams:  # everything checked before anything is written
        if not (session / video_name(c)).is_file():
            raise InputFileError(f"{session / video_name(c)}: no video of camera {c} to export")
        pose2d = session / pose2d_name(c)
        if not pose2d.is_file():
            raise InputFileError(f"{pose2d}: no face landmarks for camera {c}, so its faces "
                                 "cannot be found (run 'iaso process' on the session)")
        table = csvio.read_pose2d(pose2d)
        tracks[c] = FaceTrack.from_keypoints(table.frame, table.keypoints,
                                             info.sources[c].fps or 30.0)
    out_dir = make_output_dir(out_dir)
    done = []
    for c in cams:
        with VideoFileSource(str(session / video_name(c)), c) as src:
            done.append(_write(src, tracks[c], out_dir / blurred_name(c),
                               progress or no_progress))
    return done


def _write(src, track: FaceTrack, path: Path, progress: Report) -> BlurredVideo:
    from capture.video import FILE_CRF, VideoWriter

    result = BlurredVideo(path, 0)
    total = src.frame_count or 0
    try:
        with output_file(path) as tmp, VideoWriter(tmp, src.size, src.fps, crf=FILE_CRF) as w:
            while (frame := src.read()) is not None:
                box, how = track.box(frame.index)
                w.write(hide(frame.image, box), frame.time_s, frame.channels)
                result.found[how] += 1
                result.frames += 1
                progress(result.frames, total, f"hiding faces in {path.name}")
    except OSError as err:
        raise RecordingError(f"{path}: cannot write ({err.strerror or err})") from err
    return result
