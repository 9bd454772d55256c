"""tug.json's uncertainty fields for a single-camera session."""

from __future__ import annotations

from analysis.uncertainty import add_uncertainty, single_camera_uncertainty


def _data():
    return {"warnings": ["vertical from the body"], "trials": [
        {"metrics": {"gait_speed_m_s": {"walk_out": 1.0, "walk_back": 0.8},
                     "walk_distance_m": 3.0, "total_time_s": 9.5}},
        {"metrics": {"gait_speed_m_s": {}, "walk_distance_m": None}}]}


def test_a_single_camera_session_gets_one_sigma_uncertainties_beside_its_distances():
    rel = single_camera_uncertainty({"distance_uncertainty_rel": 0.1})
    got = add_uncertainty(_data(), rel, ["the camera's intrinsics are assumed"])
    m = got["trials"][0]["metrics"]
    assert m["gait_speed_uncertainty_m_s"] == {"walk_out": 0.1, "walk_back": 0.08}
    assert m["walk_distance_uncertainty_m"] == 0.3 and m["total_time_s"] == 9.5
    assert got["trials"][1]["metrics"]["walk_distance_uncertainty_m"] is None
    assert got["uncertainty"]["distances_and_speeds_relative"] == 0.1
    assert got["warnings"][:2] == ["vertical from the body", "the camera's intrinsics are assumed"]
    assert "uncertain by about 10 %" in got["warnings"][2]
    # one camera's joint angles are not exact: the warning must not say they are
    assert "joint angles from one camera are approximate (knee and hip flexion about 15 deg" \
        in got["warnings"][2]


def test_a_calibrated_session_keeps_its_figures_and_gets_its_warnings():
    got = add_uncertainty(_data(), single_camera_uncertainty(None), ["w"])
    assert "uncertainty" not in got and got["warnings"] == ["vertical from the body", "w"]
    assert "gait_speed_uncertainty_m_s" not in got["trials"][0]["metrics"]
