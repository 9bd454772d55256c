"""The ``iaso`` command itself."""

from __future__ import annotations

import os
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


def test_verbosity_flags_anywhere_on_the_line():
    from iaso.cli import _verbosity_first, build_parser

    argv = ["classify", "take", "--offline", "-q", "-vv", "--", "-q"]
    assert _verbosity_first(argv) == ["-q", "-vv", "classify", "take", "--offline", "--", "-q"]
    args = build_parser().parse_args(_verbosity_first(["models", "-v", "-q"]))
    assert args.verbose == 1 and args.quiet and args.command == "models"


def _namespace(func, verbose=0):
    import argparse

    return argparse.Namespace(func=func, verbose=verbose, quiet=False)


def test_exit_codes_tell_bad_input_from_failed_writes_from_bugs(capsys):
    from iaso.cli import run
    from iaso.errors import EXIT_INTERNAL, EXIT_IO, EXIT_USAGE, RecordingError, UsageError

    def raises(err):
        def handler(_args):
            raise err
        return handler

    assert run(_namespace(raises(UsageError("--fps must be positive")))) == EXIT_USAGE == 2
    assert run(_namespace(raises(RecordingError("take/cam0.mp4: write failed")))) == EXIT_IO
    assert run(_namespace(raises(OSError(28, "No space left on device", "take/p.csv")))) \
        == EXIT_IO == 74
    assert run(_namespace(raises(OSError(36, "File name too long", "o" * 300)))) == EXIT_USAGE
    assert run(_namespace(raises(KeyError("cam9")))) == EXIT_INTERNAL == 70
    lines = capsys.readouterr().err.splitlines()
    assert lines == ["iaso: error: --fps must be positive",
                     "iaso: error: take/cam0.mp4: write failed",
                     "iaso: error: take/p.csv: No space left on device",
                     f"iaso: error: {'o' * 300}: name too long (a file or folder name may have "
                     "at most 255 bytes, a path 4096); choose a shorter one",
                     "iaso: internal error: KeyError: 'cam9' (a bug; 'iaso -v ...' prints where)"]
    assert run(_namespace(raises(KeyError("cam9")), verbose=1)) == EXIT_INTERNAL
    assert "Traceback (most recent call last)" in capsys.readouterr().err


def test_python_dash_m_iaso():
    out = subprocess.run([sys.executable, "-m", "iaso", "--version"], capture_output=True,
                         text=True, check=True).stdout
    assert out.startswith("iaso-mocap ")


def test_native_log_lines_are_dropped_and_the_rest_passes():
    code = (
        "import os, sys\n"
        "from iaso.native_logs import filtered_native_stderr\n"
        "with filtered_native_stderr():\n"
        "    os.write(2, b'INFO: Created TensorFlow Lite XNNPACK delegate for CPU.\\n')\n"
        "    os.write(2, b'WARNING: All log messages before absl::InitializeLog() is called"
        " are written to STDERR\\n')\n"
        "    os.write(2, b'W0000 00:00:1797488534.730928    1242 inference_feedback_manager"
        ".cc:114] Feedback manager requires a model\\n')\n"
        "    os.write(2, b'[h264 @ 0x55] a native line that is not a log line\\n')\n"
        "    print('iaso: a warning of ours', file=sys.stderr)\n"
        "print('after', file=sys.stderr)\n")
    err = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stderr
    # the pump thread may pass its line on after ours: compare as sets
    assert sorted(err.splitlines()) == ["[h264 @ 0x55] a native line that is not a log line",
                                        "after", "iaso: a warning of ours"]


@pytest.mark.slow
def test_mediapipe_says_nothing_on_stderr_unless_verbose(demo, tmp_path):
    """Before: 7 of the 14 stderr lines of a two-camera ``iaso -q record`` were MediaPipe's."""
    from iaso.native_logs import NATIVE_LINE

    video = str(demo / "videos" / "cam01.mp4")
    counts = []
    for flag in ("-q", "-v"):
        err = subprocess.run([sys.executable, "-m", "iaso", "record", "--source", video,
                              "--out", str(tmp_path / flag), "--max-frames", "3", flag],
                             capture_output=True, env={k: v for k, v in os.environ.items()
                                                       if k != "GLOG_minloglevel"}).stderr
        counts.append(sum(bool(NATIVE_LINE.match(line)) for line in err.splitlines()))
    assert counts[0] == 0 and counts[1] >= 2
