"""Who may read a recording: its user only by default, or one clinic group.

Sessions hold videos of patients' faces and bodies. Session folders are made ``0700`` and the
files written into them ``0600``, whatever the umask. Where a clinic's staff share one account
group, set ``IASO_SESSION_GROUP`` to that group (in the robot's service file, a login profile
or ``/etc/environment``): session folders are then ``2770`` (set-group-ID, so everything
created inside belongs to the group) and files ``0660``, owned by that group. The ``iaso``
command and the app also write everything else (reports, exports, calibrations) under the
matching umask (``077``, or ``007`` with a group).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

from iaso.errors import RecordingError, UsageError

GROUP_ENV = "IASO_SESSION_GROUP"


@dataclass(frozen=True)
class Access:
    """Who may read sessions: the user only (``group`` None) or also ``group`` (id ``gid``)."""

    group: str | None = None
    gid: int | None = None

    @property
    def dir_mode(self) -> int:
        return 0o2770 if self.group else 0o700

    @property
    def file_mode(self) -> int:
        return 0o660 if self.group else 0o600

    @property
    def umask(self) -> int:
        return 0o007 if self.group else 0o077

    def describe(self) -> str:
        return f"shared with group {self.group}" if self.group else "private to its user"


def access_from_environment(environ: Mapping[str, str] | None = None) -> Access:
    """The `Access` ``IASO_SESSION_GROUP`` asks for; `UsageError` when the group does not
    exist or the user is not in it (the folders could not be given to it)."""
    environ = os.environ if environ is None else environ
    name = environ.get(GROUP_ENV, "").strip()
    if not name:
        return Access()
    import grp

    try:
        gid = grp.getgrnam(name).gr_gid
    except KeyError as err:
        raise UsageError(f"{GROUP_ENV}={name}: no such group") from err
    if os.geteuid() != 0 and gid not in (os.getegid(), *os.getgroups()):
        raise UsageError(f"{GROUP_ENV}={name}: you are not a member of group {name}, so "
                         "sessions cannot be shared with it")
    return Access(name, gid)


@contextlib.contextmanager
def umask_for(access: Access) -> Iterator[None]:
    """Create everything inside the block under ``access``'s umask (restored after)."""
    old = os.umask(access.umask)
    try:
        yield
    finally:
        os.umask(old)


def make_session_dir(folder: Path, access: Access | None = None) -> Path:
    """Create ``folder`` (and its parents) and give it ``access``'s mode and group, whatever
    the umask; `RecordingError` when it cannot be made or restricted."""
    access = access or access_from_environment()
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        _restrict(folder, access.dir_mode, access)
    except OSError as err:
        raise RecordingError(f"{folder}: output folder is not writable ({err.strerror})") \
            from err
    return folder


def secure_files(paths: Iterable[Path], access: Access | None = None) -> None:
    """Give the files that exist among ``paths`` ``access``'s mode and group (files made by
    libraries that ignore the umask, or before it was set)."""
    access = access or access_from_environment()
    for path in paths:
        try:
            _restrict(Path(path), access.file_mode, access)
        except FileNotFoundError:
            continue
        except OSError as err:
            raise RecordingError(f"{path}: cannot restrict access ({err.strerror})") from err


def _restrict(path: Path, mode: int, access: Access) -> None:
    if access.gid is not None and path.stat().st_gid != access.gid:
        os.chown(path, -1, access.gid)
    os.chmod(path, mode)
