"""One writer per session, never two takes mixed, a truthful status, private files: the
recorder and the session description under faults (a second writer, a killed writer, a full
disk, a failing encoder, any umask)."""

from __future__ import annotations

import contextlib
import json
import logging
import os
import signal
import stat
import subprocess
import sys
import time

import numpy as np
import pytest

from capture.recorder import RESERVE_FILE, RecorderOptions, SessionRecorder, prepare_folder
from iaso import csvio
from iaso.errors import RecordingError, UsageError
from iaso.lock import LOCK_FILE, SessionLock, holder
from iaso.privacy import GROUP_ENV, access_from_environment
from iaso.session import (
    SESSION_FILE,
    SessionInfo,
    SessionStatus,
    SourceInfo,
    read_session_info,
    write_session_info,
)
from iaso.skeleton import N_LANDMARKS

SIZE, FPS = (64, 48), 20.0


def _info(cameras: int = 1) -> SessionInfo:
    return SessionInfo(sources=[SourceInfo(c, f"cam{c}", "video", f"cam{c}.mp4", FPS, *SIZE)
                                for c in range(cameras)],
                       mode="single", world_frame="test", up_axis="-y", start_unix=time.time(),
                       start_iso="2026-01-01T00:00:00+00:00")


def _open(folder, cameras: int = 1, **options) -> SessionRecorder:
    prepare_folder(folder, overwrite=options.pop("overwrite", False))
    return SessionRecorder(folder, _info(cameras), [SIZE] * cameras, [FPS] * cameras,
                           RecorderOptions(**options))


def _write(rec: SessionRecorder, frames: int = 5, cameras: int = 1) -> None:
    kp = np.column_stack([np.full(N_LANDMARKS, 30.0), np.full(N_LANDMARKS, 20.0),
                          np.ones(N_LANDMARKS)])
    for f in range(frames):
        for c in range(cameras):
            rec.add_frame(c, np.full((SIZE[1], SIZE[0], 3), 10 * f, np.uint8), f / FPS, kp)
        rec.add_pose3d(f, f / FPS, 0.0, np.zeros((N_LANDMARKS, 3)), np.ones(N_LANDMARKS),
                       np.ones(N_LANDMARKS, int))


def test_a_second_writer_is_refused_with_who_holds_the_folder(tmp_path):
    out = tmp_path / "take"
    rec = _open(out)
    with pytest.raises(UsageError) as err:  # the folder is taken: exit 2
        _open(out)  # a second take into the same folder, while the first writes
    msg = str(err.value)
    assert msg.startswith(f"{out}: another take is being written into it (")
    assert f"pid {os.getpid()}" in msg and "choose another --out or wait for it to end" in msg
    _write(rec)
    rec.close(SessionStatus.COMPLETE)
    assert not (out / LOCK_FILE).exists() and holder(out) is None  # let go at the end
    assert not (out / RESERVE_FILE).exists()
    assert len(csvio.read_pose3d(out / "pose3d.csv")) == 5


def test_a_lock_left_by_a_killed_writer_is_taken_over(tmp_path):
    code = ("import sys, time; from iaso.lock import SessionLock; "
            "SessionLock(sys.argv[1], 'iaso record').acquire(); print('held', flush=True); "
            "time.sleep(60)")
    proc = subprocess.Popen([sys.executable, "-c", code, str(tmp_path)], stdout=subprocess.PIPE,
                            text=True)
    try:
        assert proc.stdout.readline().strip() == "held"
        who = holder(tmp_path)
        assert who["pid"] == proc.pid and who["command"] == "iaso record"
        with pytest.raises(UsageError, match=f"iaso record, pid {proc.pid} on "):
            SessionLock(tmp_path).acquire()
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    assert (tmp_path / LOCK_FILE).exists()  # left behind by the killed writer ...
    assert holder(tmp_path) is None  # ... but nobody holds it
    with SessionLock(tmp_path) as lock:
        assert lock.held and holder(tmp_path)["pid"] == os.getpid()


def test_overwrite_removes_every_file_of_the_old_take_first(tmp_path):
    """The old take had two cameras and a TUG report; none of it may sit beside the new."""
    out = tmp_path / "take"
    rec = _open(out, cameras=2)
    _write(rec, cameras=2)
    rec.close(SessionStatus.COMPLETE)
    for name in ("tug.json", "tug_phases.csv", "report.html"):
        (out / name).write_text("old")
    (out / ".process").mkdir()
    with pytest.raises(UsageError, match="already holds a session; choose another --out "
                                         "or pass --overwrite"):
        _open(out)
    rec = _open(out, overwrite=True)
    _write(rec, frames=3)
    rec.close(SessionStatus.STOPPED, "--max-frames 3")
    assert sorted(p.name for p in out.iterdir()) == [
        "cam0.mp4", "pose2d_cam0.csv", "pose3d.csv", SESSION_FILE]
    info = read_session_info(out)
    assert info.status == "stopped" and info.status_reason == "--max-frames 3"
    assert len(info.sources) == 1 and info.frames_3d == 3


def _complete_take_under_umask(out, umask: int):
    """A complete take recorded into ``out`` with the process's umask set to ``umask``."""
    old = os.umask(umask)
    try:
        rec = _open(out)
        _write(rec)
        rec.close(SessionStatus.COMPLETE)
    finally:
        os.umask(old)
    return out


@pytest.mark.parametrize("umask", [0o000, 0o022, 0o077])
def test_sessions_are_private_whatever_the_umask(tmp_path, monkeypatch, umask):
    monkeypatch.delenv(GROUP_ENV, raising=False)
    out = _complete_take_under_umask(tmp_path / "take", umask)
    assert stat.S_IMODE(out.stat().st_mode) == 0o700
    files = sorted(out.iterdir())
    assert [p.name for p in files] == ["cam0.mp4", "pose2d_cam0.csv", "pose3d.csv", SESSION_FILE]
    assert {stat.S_IMODE(p.stat().st_mode) for p in files} == {0o600}


def test_a_clinic_group_shares_sessions(tmp_path, monkeypatch):
    import grp

    group = grp.getgrgid(os.getegid()).gr_name  # a group this user is in
    monkeypatch.setenv(GROUP_ENV, group)
    out = _complete_take_under_umask(tmp_path / "take", 0o022)
    assert stat.S_IMODE(out.stat().st_mode) == 0o2770  # set-group-ID: new files the group's
    for p in out.iterdir():
        assert stat.S_IMODE(p.stat().st_mode) == 0o660 and p.stat().st_gid == os.getegid()


def test_a_clinic_group_that_does_not_exist_is_refused():
    with pytest.raises(UsageError, match="IASO_SESSION_GROUP=no-such-clinic: no such group"):
        access_from_environment({GROUP_ENV: "no-such-clinic"})


def test_a_session_left_recording_by_a_dead_writer_is_marked_interrupted(tmp_path, caplog):
    out = tmp_path / "take"
    rec = _open(out)
    _write(rec)
    # the writer dies here: no close (its lock goes with the process; here, by hand)
    (out / (SESSION_FILE + ".tmp")).write_text("{half a description")
    rec._lock.release()
    assert json.loads((out / SESSION_FILE).read_text())["status"] == "recording"
    with caplog.at_level(logging.WARNING):
        info = read_session_info(out)
    assert info.status == "interrupted"
    assert "found still recording with no writer by" in info.status_reason
    assert f"{out}: the take was interrupted" in caplog.text and "marked interrupted" in \
        caplog.text
    assert json.loads((out / SESSION_FILE).read_text())["status"] == "interrupted"
    assert not (out / (SESSION_FILE + ".tmp")).exists()
    assert len(csvio.read_pose3d(out / "pose3d.csv")) >= 0  # what was written still parses


def test_a_session_being_recorded_is_not_marked(tmp_path):
    out = tmp_path / "take"
    rec = _open(out)
    _write(rec)
    assert read_session_info(out).status == "recording"  # its writer is alive
    rec.close(SessionStatus.COMPLETE)
    assert read_session_info(out).status == "complete"


def test_older_versions_stopped_status_reads_as_stopped(tmp_path):
    info = _info()
    info.status = "complete (stopped by user)"
    write_session_info(tmp_path, info)
    assert read_session_info(tmp_path).status == "stopped"
    info.status = "finished"
    write_session_info(tmp_path, info)
    with pytest.raises(Exception, match="status must be one of recording, complete, stopped, "
                                        "failed, interrupted, got 'finished'"):
        read_session_info(tmp_path)


def test_a_failing_encoder_fails_the_take_and_says_why(tmp_path):
    out = tmp_path / "take"
    rec = _open(out)
    _write(rec, frames=2)

    def broken(*_a, **_k):
        raise ValueError("encoder exploded")

    rec._video[0].writer.write = broken
    with pytest.raises(RecordingError, match=r"cam0\.mp4: video write failed \(ValueError: "
                                             r"encoder exploded\)"):
        for _ in range(20):  # the error surfaces on the take's thread, never a hang
            _write(rec, frames=1)
    with pytest.raises(RecordingError, match="encoder exploded"):
        rec.close(SessionStatus.COMPLETE)
    info = read_session_info(out)
    assert info.status == "failed" and "encoder exploded" in info.status_reason
    assert len(csvio.read_pose3d(out / "pose3d.csv")) >= 2  # the rows before stay


def test_a_full_disk_fails_the_take_keeps_its_rows_and_says_why(small_disk):
    """The disk fills mid-take: the reserve set aside at the start lets every file close and
    session.json say failed, with the reason (it used to stay "recording" for ever)."""
    disk = small_disk("2m")
    out = disk / "take"
    rec = _open(out)
    big = np.random.default_rng(0).integers(0, 255, (SIZE[1], SIZE[0], 3), dtype=np.uint8)
    kp = np.column_stack([np.full(N_LANDMARKS, 30.0), np.full(N_LANDMARKS, 20.0),
                          np.ones(N_LANDMARKS)])
    _write(rec, frames=5)
    filler = disk / "other-program.bin"  # another program takes what is left
    with pytest.raises(RecordingError, match="No space left on device") as err:
        with filler.open("wb") as f, contextlib.suppress(OSError):
            while True:
                f.write(b"\0" * 65536)
                f.flush()
        for k in range(5, 10_000):
            rec.add_frame(0, big, k / FPS, kp)
            rec.add_pose3d(k, k / FPS, 0.0, np.zeros((N_LANDMARKS, 3)), np.ones(N_LANDMARKS),
                           np.ones(N_LANDMARKS, int))
    with contextlib.suppress(RecordingError):  # closing says what it could not finish too
        rec.close(SessionStatus.FAILED, str(err.value))  # as the take does
    info = read_session_info(out)
    assert info.status == "failed" and "No space left on device" in info.status_reason
    assert info.frames_3d >= 5 and info.sources[0].frames >= 5
    assert len(csvio.read_pose3d(out / "pose3d.csv")) >= 5
    assert sorted(p.name for p in out.iterdir()) == [
        "cam0.mp4", "pose2d_cam0.csv", "pose3d.csv", SESSION_FILE]  # no .tmp, no lock


def test_a_session_json_that_cannot_be_written_leaves_no_temporary_file(small_disk):
    disk = small_disk("64k")
    info = _info()
    info.extra["padding"] = "x" * 200_000  # larger than the disk
    with pytest.raises(RecordingError, match=f"{disk}/session.json: cannot write \\(No space "
                                             "left on device\\)"):
        write_session_info(disk, info)
    assert list(disk.iterdir()) == []
