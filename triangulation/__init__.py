"""Turning 2D landmarks from calibrated cameras into 3D: DLT and its refinements."""
