"""The ``iaso`` command itself."""

from __future__ import annotations

import subprocess
import sys

import pytest

from iaso.cli import _attach_axis_values, main


def test_negative_axis_values_are_not_taken_for_options():
    assert _attach_axis_values(["tug", "x.csv", "--up", "-y", "--out", "d"]) == [
        "tug", "x.csv", "--up=-y", "--out", "d"]
    assert _attach_axis_values(["--up", "-q"]) == ["--up", "-q"]


def test_unknown_command_is_one_line_exit_2(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["bogus"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "invalid choice: 'bogus'" in err[0]


def test_help_lists_the_commands_without_loading_mediapipe():
    code = ("import sys; from iaso.cli import build_parser; build_parser(); "
            "print('mediapipe' in sys.modules, 'cv2' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["False", "False"]
