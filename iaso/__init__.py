"""Shared core of iaso-mocap: the skeleton, the error hierarchy, the session format, the camera
model (`iaso.rig`) and the linear triangulation (`iaso.dlt`)."""

__version__ = "0.1.0"
