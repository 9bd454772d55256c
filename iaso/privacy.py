"""Who may read what the project writes: its user only by default, or one clinic group.

Sessions hold videos of patients' faces and bodies, and everything made from them (TUG
reports, posture labels, angles, exports, replays, blurred videos, calibrations and their
coverage images) is about a patient too. So every folder the project creates is ``0700`` and
every file it writes ``0600``, whatever the umask. Where a clinic's staff share one account
group, set ``IASO_SESSION_GROUP`` to that group (in the robot's service file, a login profile
or ``/etc/environment``): folders are then ``2770`` (set-group-ID, so everything created
inside belongs to the group) and files ``0660``, owned by that group.

Writers use `output_file` (a file written aside, given its mode and renamed into place) and
`make_output_dir` (the folders it creates; an existing folder the user named keeps its own
mode) or, for a session folder, `make_session_dir` (restricted even when it exists);
`secure_files` and `secure_tree` restrict what a library wrote itself. The ``iaso`` command
and the app also run under the matching umask (``077``, or ``007`` with a group:
`umask_for`), so even a library's own temporary files are never readable by others.
"""

from __future__ import annotations

import contextlib
import errno
import os
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

from iaso.errors import RecordingError, UsageError, name_too_long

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
    the umask; `RecordingError` when it cannot be made or restricted, `UsageError` when its
    name is longer than the file system allows."""
    access = access or access_from_environment()
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        _restrict(folder, access.dir_mode, access)
    except OSError as err:
        if err.errno == errno.ENAMETOOLONG:
            raise name_too_long(folder) from err
        raise RecordingError(f"{folder}: output folder is not writable ({err.strerror})") \
            from err
    return folder


def make_output_dir(folder: str | os.PathLike[str], access: Access | None = None) -> Path:
    """Create ``folder`` and its missing parents, each with ``access``'s folder mode and
    group whatever the umask; folders that exist already keep theirs (a folder the user
    chose, such as their home). `RecordingError` when one cannot be made, `UsageError`
    when a name in it is longer than the file system allows.
    """
    access = access or access_from_environment()
    folder = Path(folder)
    try:
        missing = [p for p in (folder, *folder.parents) if not p.exists()]
    except OSError as err:  # a name longer than the file system allows
        raise _cannot_create(folder, err) from err
    for level in reversed(missing):
        try:
            level.mkdir(mode=0o700)
            _restrict(level, access.dir_mode, access)
        except FileExistsError:
            continue  # made meanwhile by another writer: theirs
        except OSError as err:
            raise _cannot_create(level, err) from err
    return folder


def _cannot_create(folder: Path, err: OSError) -> UsageError | RecordingError:
    """A name the file system finds too long is a bad argument (exit 2); the rest a failed
    write."""
    if err.errno == errno.ENAMETOOLONG:
        return name_too_long(folder)
    return RecordingError(f"{folder}: cannot create folder ({err.strerror})")


@contextlib.contextmanager
def output_file(path: str | os.PathLike[str], access: Access | None = None) -> Iterator[Path]:
    """Write ``path`` whole and private: yield a temporary file beside it, already created
    with ``access``'s mode (so it is never readable by others, whatever the umask) and
    ending in the same suffix (libraries that choose a format by it still do); when the
    block ends normally it is given ``access``'s mode and group and renamed over ``path``,
    otherwise deleted.

    An ``OSError`` is raised as it is: the caller names what it was writing.
    """
    access = access or access_from_environment()
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    try:
        os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, access.file_mode))
        yield tmp
        _restrict(tmp, access.file_mode, access)
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)


def secure_tree(folder: str | os.PathLike[str], access: Access | None = None) -> None:
    """Give ``folder``, the folders inside it and their files ``access``'s modes and group
    (a folder a library wrote itself, e.g. a rosbag2)."""
    access = access or access_from_environment()
    folder = Path(folder)
    try:
        for path in (folder, *sorted(folder.rglob("*"))):
            _restrict(path, access.dir_mode if path.is_dir() else access.file_mode, access)
    except OSError as err:
        raise RecordingError(f"{folder}: cannot restrict access ({err.strerror})") from err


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
