"""Camera models, calibration files and board calibration."""
