"""Everything the commands write is private whatever the umask (#20 item 4): folders they
create ``0700``, files ``0600``; with ``IASO_SESSION_GROUP`` folders ``2770`` and files
``0660`` of that group. Each command family is run under the umasks 000, 022 and 077 on a
session of a synthetic TUG (the session's own files made private by the same helper); the
writers are also called directly (as the app does) under umask 000.
"""

from __future__ import annotations

import grp
import os
import stat
from pathlib import Path

import numpy as np
import pytest

from iaso.cli import main
from iaso.csvio import read_pose3d
from iaso.errors import RecordingError, UsageError
from iaso.privacy import (
    GROUP_ENV,
    Access,
    make_output_dir,
    make_session_dir,
    output_file,
    secure_tree,
)
from tests.analysis import synthetic as syn
from tests.kinematics.sessions import write_session

UMASKS = [0o000, 0o022, 0o077]


@pytest.fixture(autouse=True)
def _no_clinic_group(monkeypatch):
    monkeypatch.delenv(GROUP_ENV, raising=False)


@pytest.fixture
def umask(request):
    old = os.umask(request.param)
    yield request.param
    os.umask(old)


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def _modes(root: Path) -> dict[str, int]:
    """Mode of every folder and file under ``root`` (relative names)."""
    return {str(p.relative_to(root)): _mode(p) for p in sorted(root.rglob("*"))}


def _private(root: Path) -> None:
    modes = _modes(root)
    assert modes, f"nothing written under {root}"
    wrong = {name: oct(m) for name, m in modes.items()
             if m != (0o700 if (root / name).is_dir() else 0o600)}
    assert not wrong, f"not private: {wrong}"


@pytest.fixture(scope="module")
def tug_points() -> np.ndarray:
    pts, _ = syn.recording((1,), pause_s=0.5)
    return pts


@pytest.fixture
def session(tmp_path, tug_points) -> Path:
    return write_session(tmp_path / "take", tug_points, fps=30.0)


# -- the helper -------------------------------------------------------------------------------

@pytest.mark.parametrize("umask", UMASKS, indirect=True)
def test_output_file_is_private_and_whole(tmp_path, umask):
    path = tmp_path / "out.csv"
    path.write_text("old take")
    os.chmod(path, 0o644)
    with output_file(path) as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".csv"
        assert _mode(tmp) == 0o600  # before a byte is written
        tmp.write_text("new take")
    assert path.read_text() == "new take" and _mode(path) == 0o600
    with pytest.raises(ZeroDivisionError), output_file(path) as tmp:
        tmp.write_text("half")
        1 / 0  # noqa: B018
    assert path.read_text() == "new take"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]  # nothing left aside


@pytest.mark.parametrize("umask", UMASKS, indirect=True)
def test_output_folders_made_private_and_a_chosen_folder_left_alone(tmp_path, umask):
    chosen = tmp_path / "reports"
    chosen.mkdir()
    os.chmod(chosen, 0o755)
    make_output_dir(chosen / "p01" / "visit1")
    assert _mode(chosen) == 0o755
    assert _mode(chosen / "p01") == _mode(chosen / "p01" / "visit1") == 0o700


def test_a_folder_that_cannot_be_made_is_one_line(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(RecordingError, match=r"file/sub: cannot create folder \(Not a "):
        make_output_dir(tmp_path / "file" / "sub")


@pytest.mark.parametrize("make", [make_output_dir, make_session_dir])
def test_a_folder_name_too_long_is_bad_input_not_a_failed_write(tmp_path, make):
    long = tmp_path / ("x" * 300)
    with pytest.raises(UsageError, match=r"x{300}/take: name too long \(a file or folder name may "
                                         r"have at most 255 bytes, a path 4096\); choose a "
                                         r"shorter one$"):
        make(long / "take")
    assert list(tmp_path.iterdir()) == []


def test_a_clinic_group_gets_group_modes(tmp_path):
    gid = os.getegid()
    access = Access(grp.getgrgid(gid).gr_name, gid)
    make_output_dir(tmp_path / "a" / "b", access)
    with output_file(tmp_path / "a" / "b" / "f.json", access) as tmp:
        tmp.write_text("{}")
    assert _mode(tmp_path / "a") == _mode(tmp_path / "a" / "b") == 0o2770
    assert _mode(tmp_path / "a" / "b" / "f.json") == 0o660
    (tmp_path / "bag").mkdir(mode=0o755)
    (tmp_path / "bag" / "x.db3").write_text("")
    secure_tree(tmp_path / "bag", access)
    assert _modes(tmp_path / "bag") == {"x.db3": 0o660} and _mode(tmp_path / "bag") == 0o2770


# -- every command family ---------------------------------------------------------------------

@pytest.mark.parametrize("umask", UMASKS, indirect=True)
def test_tug_outputs_are_private(session, tmp_path, umask, capsys):
    out = tmp_path / "reports" / "p01"  # two folders made
    assert main(["tug", str(session), "--out", str(out), "--pdf"]) == 0, capsys.readouterr().err
    assert _modes(tmp_path / "reports") == {
        "p01": 0o700, "p01/report.html": 0o600, "p01/report.pdf": 0o600,
        "p01/tug.json": 0o600, "p01/tug_phases.csv": 0o600}
    assert _mode(tmp_path / "reports") == 0o700
    # into the session folder, over an old report a careless copy left world-readable
    (session / "report.html").write_text("old")
    os.chmod(session / "report.html", 0o644)
    assert main(["tug", str(session), "--out", str(session)]) == 0
    _private(session)
    assert "Timed Up and Go" in (session / "report.html").read_text()


def test_tug_outputs_are_the_clinic_groups(session, tmp_path, monkeypatch, capsys):
    group = grp.getgrgid(os.getegid()).gr_name
    monkeypatch.setenv(GROUP_ENV, group)
    old = os.umask(0o077)  # a user's private umask does not keep the group out
    try:
        assert main(["tug", str(session), "--out", str(tmp_path / "r")]) == 0, \
            capsys.readouterr().err
    finally:
        os.umask(old)
    assert _modes(tmp_path / "r") == {"report.html": 0o660, "tug.json": 0o660,
                                      "tug_phases.csv": 0o660}
    assert _mode(tmp_path / "r") == 0o2770
    assert {p.stat().st_gid for p in (tmp_path / "r").iterdir()} == {os.getegid()}


@pytest.mark.parametrize("umask", UMASKS, indirect=True)
def test_classify_outputs_are_private(session, tmp_path, umask, capsys):
    out = tmp_path / "out"
    out.mkdir()
    assert main(["classify", str(session), "--out", str(out / "labelled.csv")]) == 0
    assert main(["classify", str(session), "--offline"]) == 0  # in place
    samples = out / "samples.csv"
    from classifier.features import posture_features
    from classifier.model import SampleTable, write_samples

    pts = read_pose3d(session / "pose3d.csv").points
    f = posture_features(pts, "+z")[::10]
    labels = np.where(np.arange(len(f)) % 2 == 0, "sitting", "standing")
    write_samples(samples, SampleTable(np.full(len(f), "s"), np.arange(len(f)), labels, f))
    assert main(["classify", "train", "--samples", str(samples), "--out",
                 str(out / "model.json"), "--neighbors", "1"]) == 0, capsys.readouterr().err
    _private(out)
    _private(session)


@pytest.mark.parametrize("umask", UMASKS, indirect=True)
def test_exports_and_angles_are_private(session, tmp_path, umask, capsys):
    out = tmp_path / "out"
    out.mkdir()
    for fmt in ("trc", "c3d", "mot"):
        assert main(["export", fmt, str(session), "--out", str(out / f"t.{fmt}")]) == 0, \
            capsys.readouterr().err
    assert main(["angles", str(session)]) == 0
    assert sorted(_modes(out)) == ["t.c3d", "t.mot", "t.trc"]
    _private(out)
    _private(session)


@pytest.mark.parametrize("umask", [0o000], indirect=True)
def test_a_rosbag_export_is_private(session, tmp_path, umask, capsys):
    pytest.importorskip("rosbags")
    out = tmp_path / "bags"
    out.mkdir()
    assert main(["export", "rosbag", str(session), "--out", str(out / "take")]) == 0, \
        capsys.readouterr().err
    assert len(_modes(out)) >= 3  # the bag folder, its metadata and its database
    _private(out)


@pytest.mark.parametrize("umask", UMASKS, indirect=True)
def test_replay_exports_are_private(session, tmp_path, umask, capsys):
    out = tmp_path / "films"
    for name in ("r.gif", "r.mp4"):
        assert main(["replay", str(session), "--export", str(out / name), "--start", "2",
                     "--end", "2.3", "--height", "96"]) == 0, capsys.readouterr().err
    assert _modes(out) == {"r.gif": 0o600, "r.mp4": 0o600}
    assert _mode(out) == 0o700


@pytest.mark.parametrize("umask", UMASKS, indirect=True)
def test_calibration_outputs_are_private(demo, tmp_path, umask, capsys):
    src = demo / "calibration" / "Calib.qca.txt"
    out = tmp_path / "cal"
    assert main(["calibration", "import", "--from", "qualisys", str(src), "--out",
                 str(out / "rig.toml")]) == 0, capsys.readouterr().err
    assert main(["calibration", "import", "--from", "qualisys", str(src), "--to",
                 "opencv-yaml", "--out", str(out / "rig.yml")]) == 0
    assert main(["calibrate", "board", "--board", "chessboard:9x6:20", "--out",
                 str(out / "board.png")]) == 0, capsys.readouterr().err
    assert sorted(_modes(out)) == ["board.png", "rig.toml", "rig.yml"]
    _private(out)
    assert _mode(out) == 0o700


# -- the writers on their own (the app calls them without the command's umask) ----------------

def test_every_writer_is_private_under_umask_000(session, demo, tmp_path, tug_points):
    from analysis.model import SHIPPED_MODEL, TugModel
    from calibration.importers import opencv_yaml, qualisys
    from calibration.toml_io import save_rig
    from classifier.model import default_model, save_model
    from exports.c3dfile import write_c3d
    from exports.mot import write_mot
    from exports.trc import write_trc
    from iaso import csvio
    from iaso.skeleton import LANDMARK_NAMES
    from kinematics.session import session_angles
    from kinematics.table import write_angles
    from replay.export import export
    from replay.session_data import load_session

    out = tmp_path / "out"
    table = csvio.read_pose3d(session / "pose3d.csv")
    rig = qualisys.read(demo / "calibration" / "Calib.qca.txt")
    old = os.umask(0o000)
    try:
        make_output_dir(out)
        csvio.write_pose3d(out / "pose3d.csv", table)
        write_angles(out / "angles.csv", session_angles(session))
        save_rig(rig, out / "rig.toml")
        opencv_yaml.write(rig, out / "rig.yml")
        save_model(out / "posture.json", default_model())
        TugModel.load(SHIPPED_MODEL).save(out / "tug_model.json")
        pts = tug_points[:20] * 1000
        write_trc(out / "t.trc", pts, LANDMARK_NAMES, np.arange(20) / 30.0, 30.0, "mm")
        write_c3d(out / "t.c3d", pts, LANDMARK_NAMES, 30.0, "mm")
        write_mot(out / "t.mot", np.arange(20) / 30.0, np.zeros((20, 2)), ["a", "b"])
        export(load_session(session), out / "r.gif", start_s=2.0, end_s=2.2, height=64)
    finally:
        os.umask(old)
    assert len(_modes(out)) == 10
    _private(out)


@pytest.mark.slow
@pytest.mark.parametrize("umask", [0o000], indirect=True)
def test_a_real_take_and_everything_made_from_it_is_private(demo, tmp_path, umask, capsys):
    """``iaso record`` of the demo's cam01 into a new folder, then ``process`` and ``export
    video --blur-faces``, all under umask 000: nothing readable by others."""
    take = tmp_path / "sessions" / "take"
    assert main(["record", "--source", str(demo / "videos" / "cam01.mp4"), "--out", str(take),
                 "--max-frames", "30", "--no-classify", "-q"]) == 0, capsys.readouterr().err
    assert main(["process", str(take), "-q"]) == 0, capsys.readouterr().err
    assert main(["export", "video", str(take), "--out", str(tmp_path / "sessions" / "shared"),
                 "--blur-faces"]) == 0, capsys.readouterr().err
    names = set(_modes(tmp_path / "sessions"))
    assert {"take/cam0.mp4", "take/pose2d_cam0.csv", "take/pose3d.csv", "take/pose3d_raw.csv",
            "take/angles.csv", "take/session.json", "shared/cam0_faces_blurred.mp4"} <= names
    _private(tmp_path / "sessions")
    assert _mode(tmp_path / "sessions") == 0o700
