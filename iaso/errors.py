"""One exception root for the project; each area has its subclass, and the exit codes.

Messages name the file and field and say what was expected, e.g.
``calibration_data/rig.toml: [cam_1].matrix must be 3x3, got 3x4``. The CLI prints
``iaso: error: <message>`` (one line, no traceback) and exits with
:attr:`IasoError.exit_code`:

====  =====================  ===========================================================
code  name                   when
====  =====================  ===========================================================
0                            done
2     `EXIT_USAGE`           a bad flag or argument, or bad input: a missing, corrupt or
                             malformed file, a camera that cannot be opened, an output
                             path that is taken, whose folder does not exist or whose
                             name is longer than the file system allows
                             (`UsageError`, `InputFileError`, `CalibrationError`,
                             `CameraError`); argparse's own errors too
74    `EXIT_IO`              writing failed: permission denied, disk full, the device
                             gone (`RecordingError`, and any ``OSError`` not wrapped);
                             what was already written stays readable
70    `EXIT_INTERNAL`        anything else: a bug (``iaso -v`` prints the traceback)
130                          interrupted (Ctrl-C)
====  =====================  ===========================================================

74 and 70 are ``EX_IOERR`` and ``EX_SOFTWARE`` of BSD's ``sysexits.h``. Raise the narrowest
class; a new kind of failure picks one of these codes, not a new one.
"""

from __future__ import annotations

#: Exit codes of the ``iaso`` command (module docstring).
EXIT_USAGE = 2
EXIT_INTERNAL = 70
EXIT_IO = 74


class IasoError(Exception):
    """Root of every error this project raises on purpose."""

    exit_code: int = EXIT_USAGE


class UsageError(IasoError):
    """A command-line flag or argument is wrong."""


def require_positive(settings: object, names: tuple[str, ...], prefix: str = "") -> None:
    """`UsageError` naming the first of ``settings``' attributes ``names`` that is not > 0
    (NaN included): ``{prefix}{name} must be positive, got {value}``."""
    for name in names:
        value = getattr(settings, name)
        if not value > 0:
            raise UsageError(f"{prefix}{name} must be positive, got {value}")


def require_unit(settings: object, names: tuple[str, ...]) -> None:
    """`UsageError` naming the first of ``settings``' attributes ``names`` outside [0, 1]
    (NaN included): ``{name} must be between 0 and 1, got {value}``."""
    for name in names:
        value = getattr(settings, name)
        if not 0.0 <= value <= 1.0:
            raise UsageError(f"{name} must be between 0 and 1, got {value}")


#: What file systems allow, for `name_too_long`'s message (Linux's NAME_MAX and PATH_MAX).
NAME_MAX_BYTES, PATH_MAX_BYTES = 255, 4096


def name_too_long(path: object) -> UsageError:
    """The `UsageError` for an output path the file system refuses as too long
    (``ENAMETOOLONG``): a bad argument, not a failed write."""
    return UsageError(f"{path}: name too long (a file or folder name may have at most "
                      f"{NAME_MAX_BYTES} bytes, a path {PATH_MAX_BYTES}); choose a shorter one")


class InputFileError(IasoError):
    """An input file (CSV, session folder, model, video) is missing, corrupt or malformed."""


class CalibrationError(InputFileError):
    """A calibration file is missing a field, has a malformed one, or does not fit the rig."""


class CameraError(IasoError):
    """A camera cannot be opened, is busy, or stopped delivering frames."""


class RecordingError(IasoError):
    """Writing failed: a session, table, model or export (permission denied, disk full)."""

    exit_code = EXIT_IO


class BoardNotFoundError(CalibrationError):
    """No calibration board was detected where one was needed."""
