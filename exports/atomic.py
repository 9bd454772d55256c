"""Write a file aside and rename it into place only when it is complete, private
(`iaso.privacy.output_file`)."""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from iaso.errors import RecordingError, UsageError
from iaso.privacy import output_file


@contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it to ``path`` if the block ends
    normally, delete it otherwise. The file is ``0600`` (or the clinic group's ``0660``)
    whatever the umask.

    Raises
    ------
    UsageError
        When the folder does not exist or ``path`` is a folder.
    RecordingError
        When the file cannot be written or renamed (the message names the file and the
        reason).
    """
    path = Path(path)
    if path.is_dir():
        raise UsageError(f"{path}: is a folder, expected a file name")
    if not path.parent.is_dir():
        raise UsageError(f"{path}: folder {path.parent} does not exist")
    try:
        with output_file(path) as tmp:
            yield tmp
    except OSError as err:
        raise RecordingError(f"{path}: cannot write ({err.strerror})") from err
