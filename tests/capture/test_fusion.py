"""Matching a calibration's cameras to the sources: by name, by position, never guessed."""

from __future__ import annotations

import pytest

from capture.fusion import match_rig
from iaso.errors import CalibrationError, UsageError
from tests.rigs import ring_rig


def _rig():
    rig = ring_rig(3)
    for cam, name in zip(rig.cameras, ("cam01", "cam02", "cam03"), strict=True):
        cam.name = name
    return rig


def test_sources_are_matched_by_name_then_by_position():
    rig = _rig()
    assert match_rig(rig, ["cam03", "cam01"]).names == ["cam03", "cam01"]
    assert match_rig(rig, ["a", "b", "c"]).names == ["cam01", "cam02", "cam03"]
    assert match_rig(rig, ["a", "b"], ["cam02", "cam03"]).names == ["cam02", "cam03"]


def test_two_sources_with_one_file_stem_are_not_both_given_one_camera():
    """a/cam01.mp4 and b/cam01.mp4 were both matched to calibration camera cam01."""
    with pytest.raises(UsageError, match=r"sources cam01 share a name; say which calibration "
                                         r"camera each is with --calibration-cameras \(it has "
                                         r"cam01, cam02, cam03\)"):
        match_rig(_rig(), ["cam01", "cam01"])
    assert match_rig(_rig(), ["cam01", "cam01"], ["cam01", "cam02"]).names == ["cam01", "cam02"]


def test_calibration_cameras_named_twice_or_unknown_are_refused():
    with pytest.raises(UsageError, match="--calibration-cameras names cam01 more than once"):
        match_rig(_rig(), ["a", "b"], ["cam01", "cam01"])
    with pytest.raises(UsageError, match="--calibration-cameras names 1 cameras for 2 sources"):
        match_rig(_rig(), ["a", "b"], ["cam01"])
    with pytest.raises(CalibrationError, match="calibration has no camera named cam09"):
        match_rig(_rig(), ["a", "b"], ["cam01", "cam09"])
