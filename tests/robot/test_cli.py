"""The robot commands' bad input: one clear line and exit code 2, no traceback."""

from __future__ import annotations

import pytest

from iaso.cli import main


def test_fuser_without_a_calibration_file(tmp_path, capsys):
    assert main(["node", "fuser", "--calibration", str(tmp_path / "nope.toml")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("iaso: error: ") and "nope.toml" in err and err.count("\n") == 1


def test_fuser_with_a_camera_the_calibration_lacks(demo_rig_file, capsys):
    assert main(["node", "fuser", "--calibration", str(demo_rig_file), "--cameras",
                 "cam01,cam09"]) == 2
    assert "calibration has no camera named cam09" in capsys.readouterr().err


@pytest.mark.parametrize("args, message", [
    (["--topic-prefix", "iaso/"], "--topic-prefix must look like /iaso"),
    (["--domain-id", "500"], "domain id must be between 0 and 232, got 500"),
])
def test_bad_dds_options(demo_rig_file, capsys, args, message):
    assert main(["node", "fuser", "--calibration", str(demo_rig_file), *args]) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("args", [
    ["fuser", "--calibration", "rig.toml", "--min-visibility", "2"],
    ["camera", "--min-detection-confidence", "1.5"],
    ["camera", "--min-tracking-confidence", "-0.2"],
])
def test_unit_range_flags(capsys, args):
    with pytest.raises(SystemExit) as exit_:
        main(["node", *args])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and err.count("\n") == 1
    assert f"argument {args[-2]}: must be between 0 and 1, got {float(args[-1])}" in err


@pytest.mark.parametrize("value", ["-1", "nan", "2000", "fast"])
def test_a_sample_rate_that_is_no_rate_is_one_line(capsys, value):
    with pytest.raises(SystemExit) as exit_:
        main(["node", "camera", "--source", "0", "--name", "cam01", "--sample-hz", value])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and err.count("\n") == 1
    assert "argument --sample-hz: " in err


def test_a_start_time_needs_a_file_played_as_a_camera(capsys):
    assert main(["node", "camera", "--source", "a.mp4", "--name", "cam01",
                 "--start-at", "1797000000"]) == 2
    err = capsys.readouterr().err
    assert err == "iaso: error: --start-at plays a file as a camera: it needs --realtime\n"


def test_record_publish_checks_its_options_before_capturing(demo, tmp_path, capsys):
    rc = main(["record", "--source", str(demo / "videos" / "cam01.mp4"), "--out",
               str(tmp_path / "take"), "--publish", "--topic-prefix", "/9"])
    assert rc == 2 and "--topic-prefix must look like" in capsys.readouterr().err
    assert not (tmp_path / "take").exists()


def test_export_of_something_that_is_not_a_session(tmp_path, capsys):
    assert main(["export", "rosbag", str(tmp_path), "--out", str(tmp_path / "bag")]) == 2
    assert "not a session folder (no session.json)" in capsys.readouterr().err
