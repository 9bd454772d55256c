"""Calibration files (canonical TOML, other tools' formats), board calibration and rig refinement;
the camera model itself is `iaso.rig`."""
