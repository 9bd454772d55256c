"""Sequential frames for calibration from a device index, a video file, an image folder or a
quoted glob (``"calib/cam0_*.png"``).

Calibration reads with the capture's reader (`iaso.sources`: the same decoder, the same RGB
frames), without its clocks and threads: frames in order, each named for the messages
(``clip.mp4#12``, ``view_03.png``), every ``step``-th one kept.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

import numpy as np
import numpy.typing as npt

from iaso import sources
from iaso.errors import InputFileError


@dataclass(frozen=True)
class Frame:
    """One RGB image of a source: ``index`` counts frames read (0-based) before any step."""

    index: int
    name: str
    image: npt.NDArray[np.uint8]


def source_kind(spec: str) -> str:
    """``"device"``, ``"video"`` or ``"images"`` (`iaso.sources.source_kind`);
    `InputFileError` when ``spec`` names nothing that exists."""
    kind = sources.source_kind(spec)
    if kind == "video" and not Path(spec).is_file():
        raise InputFileError(f"--source {spec}: no such file, folder or camera index")
    return kind


class FrameSource:
    """Frames of one source, in order; a context manager.

    Parameters
    ----------
    spec : str
        Device index, video path, image folder or glob.
    step : int
        Keep every ``step``-th frame (videos and devices; images are all kept).
    max_frames : int or None
        Stop after this many frames have been read (devices: required in tests).
    """

    def __init__(self, spec: str, *, step: int = 1, max_frames: int | None = None) -> None:
        if step < 1:
            raise ValueError(f"step must be >= 1, got {step}")
        self.spec = spec
        self.kind = source_kind(spec)
        self.step = step if self.kind != "images" else 1
        self.max_frames = max_frames
        self._source: sources.FrameSource | None = None

    @property
    def live(self) -> bool:
        return self.kind == "device"

    def __enter__(self) -> FrameSource:
        source = sources.open_source(self.spec, 0)
        source.open()
        self._source = source
        return self

    def __exit__(self, et: type[BaseException] | None, ev: BaseException | None,
                 tb: TracebackType | None) -> None:
        if self._source is not None:
            self._source.close()
            self._source = None

    def __iter__(self) -> Iterator[Frame]:
        if self._source is None:
            with self:
                yield from self._frames()
            return
        yield from self._frames()

    def _frames(self) -> Iterator[Frame]:
        src = self._source
        files = src.files if isinstance(src, sources.ImageFolderSource) else None
        index = 0
        while self.max_frames is None or index < self.max_frames:
            if index % self.step:  # skipped: decoded, not converted
                if not src.skip():
                    return
                index += 1
                continue
            frame = src.read()
            if frame is None:
                return
            name = files[index].name if files is not None else f"{Path(self.spec).name}#{index}"
            yield Frame(index, name, frame.image)
            index += 1
