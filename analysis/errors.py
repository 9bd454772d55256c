"""Errors of the TUG analysis: unusable recordings (all exit 2 through the CLI)."""

from __future__ import annotations

from iaso.errors import InputFileError


class TugInputError(InputFileError):
    """A recording that cannot be analysed as a Timed Up and Go."""


class LandmarkError(TugInputError):
    """The landmarks the analysis needs (hips, knees, ankles, shoulders) are missing."""


class NoPersonError(TugInputError):
    """No frame of the recording holds a person."""


class TooShortError(TugInputError):
    """The recording is too short to hold a sit-to-stand."""


class NoTrialError(TugInputError):
    """No trial (sitting, then standing up) was found."""


class HipCentredError(TugInputError):
    """Coordinates relative to the hips (no walking path): no distance, no turn point."""


class ModelFileError(InputFileError):
    """A file of learned parameters (TUG templates) that cannot be read."""
