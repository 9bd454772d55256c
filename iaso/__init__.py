"""Shared core of iaso-mocap: the skeleton, the error hierarchy and the session format."""

__version__ = "0.1.0"
