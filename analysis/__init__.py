"""Timed Up and Go analysis: body signals, phase segmentation, clinical metrics, report."""
