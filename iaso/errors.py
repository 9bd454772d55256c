"""One exception root for the project; each area has its subclass.

Messages name the file and field and say what was expected, e.g.
``calibration_data/rig.toml: [cam_1].matrix must be 3x3, got 3x4``. The CLI prints
``iaso: error: <message>`` and exits with :attr:`IasoError.exit_code`.
"""

from __future__ import annotations


class IasoError(Exception):
    """Root of every error this project raises on purpose."""

    exit_code: int = 2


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


class InputFileError(IasoError):
    """An input file (CSV, session folder, model, video) is missing, corrupt or malformed."""


class CalibrationError(InputFileError):
    """A calibration file is missing a field, has a malformed one, or does not fit the rig."""


class CameraError(IasoError):
    """A camera cannot be opened, is busy, or stopped delivering frames."""


class RecordingError(IasoError):
    """A session cannot be written (unwritable folder, disk full)."""


class BoardNotFoundError(CalibrationError):
    """No calibration board was detected where one was needed."""
