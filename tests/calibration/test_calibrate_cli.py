"""'iaso calibrate' end to end: files written, values in them, one-line errors (exit 2)."""

from __future__ import annotations

import shutil

import cv2
import numpy as np
import pytest

from calibration.boards import parse_board
from calibration.detection import detect
from calibration.toml_io import load_rig, save_rig
from iaso.cli import main
from tests.calibration.synthetic import CHESS, floor_pose, floor_rig, render_view


def _run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_board_png_is_detectable(tmp_path, capsys):
    code, out, _ = _run(capsys, "calibrate", "board", "--board", "chessboard:9x6:20",
                        "--out", str(tmp_path / "b.png"), "--dpi", "120")
    assert code == 0 and "pattern 200 x 140 mm" in out
    det = detect(parse_board("chessboard:9x6:20"), cv2.imread(str(tmp_path / "b.png")))
    assert det is not None and det.n == 54


def test_intrinsics_extrinsics_check_on_opencv_sample(shared_data, tmp_path, capsys):
    left = str(shared_data / "opencv_stereo" / "left*.jpg")
    right = str(shared_data / "opencv_stereo" / "right*.jpg")
    intr = tmp_path / "intr.toml"
    board = ["--board", "chessboard:9x6:25"]
    code, out, _ = _run(capsys, "calibrate", "intrinsics", "--source", left, *board,
                        "--name", "left", "--out", str(intr))
    assert code == 0 and "left: board in 13 of 13 frames" in out and "per-view RMS" in out
    assert _run(capsys, "calibrate", "intrinsics", "--source", right, *board, "--name",
                "right", "--out", str(intr), "--append")[0] == 0
    cams = load_rig(intr).cameras
    assert [c.name for c in cams] == ["left", "right"]
    assert cams[0].matrix[0, 0] == pytest.approx(534.7, rel=0.02)
    cover = cv2.imread(str(tmp_path / "intr_left_coverage.png"))
    assert cover.shape == (480, 640, 3)
    rig_path = tmp_path / "rig.toml"
    code, out, _ = _run(capsys, "calibrate", "extrinsics", "--source", left, "--source", right,
                        *board, "--intrinsics", str(intr), "--out", str(rig_path))
    assert code == 0 and "baseline 83.4 mm" in out
    rig = load_rig(rig_path)
    assert np.linalg.norm(rig.cameras[1].position) == pytest.approx(0.0834, rel=0.02)
    code, out, _ = _run(capsys, "calibrate", "check", "--calibration", str(rig_path),
                        "--source", left, "--source", right, *board)
    assert code == 0 and "calibration OK" in out
    # A rig that moved: the check says so and exits 1. Across the baseline the reprojection
    # shows it; along the baseline only the scale of the scene changes.
    for shift, symptom in (((0.0, 0.01, 0.0), "no longer fits"), ((0.01, 0.0, 0.0), "true size")):
        moved = load_rig(rig_path)
        moved.cameras[1].translation = moved.cameras[1].translation + np.array(shift)
        save_rig(moved, tmp_path / "moved.toml")
        code, out, err = _run(capsys, "calibrate", "check", "--calibration",
                              str(tmp_path / "moved.toml"), "--source", left, "--source", right,
                              *board)
        assert code == 1 and symptom in err and "recalibrate" in err
    yml = tmp_path / "rig.yml"
    assert _run(capsys, "calibrate", "export", "--calibration", str(rig_path), "--out",
                str(yml))[0] == 0


def _one_line_error(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.startswith("iaso: error:")]
    assert len(lines) == 1 and "Traceback" not in err
    return lines[0]


def test_no_board_found(tmp_path, capsys):
    for k in range(3):
        cv2.imwrite(str(tmp_path / f"empty{k}.png"), np.full((480, 640, 3), 90, np.uint8))
    code, _, err = _run(capsys, "calibrate", "intrinsics", "--source", str(tmp_path),
                        "--board", "chessboard:9x6:25", "--out", str(tmp_path / "x.toml"))
    line = _one_line_error(err)
    assert code == 2 and "no chessboard with 9x6 inner corners" in line
    assert "empty0.png, empty1.png, empty2.png" in line and "no contrast" in line
    assert not (tmp_path / "x.toml").exists()


def test_bad_board_spec(capsys):
    code, _, err = _run(capsys, "calibrate", "intrinsics", "--source", "0", "--board",
                        "chessboard:9x6")
    assert code == 2 and "expected chessboard:COLSxROWS:SQUARE_MM" in _one_line_error(err)


def test_too_few_views(shared_data, tmp_path, capsys):
    for name in ("left01.jpg", "left03.jpg"):
        shutil.copy(shared_data / "opencv_stereo" / name, tmp_path)
    code, _, err = _run(capsys, "calibrate", "intrinsics", "--source", str(tmp_path),
                        "--board", "chessboard:9x6:25", "--out", str(tmp_path / "x.toml"))
    assert code == 2 and "too few views" in _one_line_error(err)


def test_rms_above_threshold_needs_accept(shared_data, tmp_path, capsys):
    src = str(shared_data / "opencv_stereo" / "left*.jpg")
    args = ["calibrate", "intrinsics", "--source", src, "--board", "chessboard:9x6:25",
            "--out", str(tmp_path / "x.toml"), "--max-rms", "0.1"]
    code, _, err = _run(capsys, *args)
    assert code == 2 and "above 0.1 px: not saved" in _one_line_error(err)
    assert not (tmp_path / "x.toml").exists()
    code, _, err = _run(capsys, *args, "--accept")
    assert code == 0 and "saved only because of --accept" in err
    assert load_rig(tmp_path / "x.toml").cameras[0].matrix[0, 0] > 500


def test_views_not_synchronised(shared_data, capsys):
    folder = shared_data / "opencv_stereo"
    code, _, err = _run(capsys, "calibrate", "extrinsics", "--source", str(folder / "left*.jpg"),
                        "--source", str(folder / "right0*.jpg"), "--board", "chessboard:9x6:25")
    assert code == 2 and "views not synchronised" in _one_line_error(err)


def test_floor_command_on_rendered_views(tmp_path, capsys):
    """Three cameras see a printed board lying on the floor; their heights come back."""
    truth = floor_rig(3, distortion=False)
    c0 = truth.cameras[0]
    from calibration.floor import transform_rig

    save_rig(transform_rig(truth, c0.rotation_matrix, c0.translation, "camera cam0"),
             tmp_path / "rig.toml")
    sources = []
    for k, cam in enumerate(truth.cameras):
        folder = tmp_path / f"cam{k}"
        folder.mkdir()
        cv2.imwrite(str(folder / "floor.png"), render_view(cam, CHESS, floor_pose()))
        sources += ["--source", str(folder)]
    code, out, _ = _run(capsys, "calibrate", "floor", "--calibration", str(tmp_path / "rig.toml"),
                        *sources, "--board", CHESS.spec(), "--out", str(tmp_path / "floor.toml"))
    assert code == 0 and "rejected:" in out and "below the floor" in out
    rig = load_rig(tmp_path / "floor.toml")
    assert rig.up_axis == "+z" and rig.world_frame == "floor board"
    np.testing.assert_allclose([c.position[2] for c in rig.cameras], [1.4, 1.8, 2.2], atol=0.02)


def test_extrinsics_with_origin_frame_on_rendered_views(tmp_path, capsys):
    """Three cameras film a board waved in front of them, then lying on the floor (last
    frame): the rig comes back in the floor frame with the true camera heights."""
    from iaso.rig import Camera, Rig
    from tests.calibration.synthetic import facing_pose

    truth = floor_rig(3, distortion=False)
    rng = np.random.default_rng(7)
    poses = [facing_pose(truth, np.array([0.2, 0.1, 0.6]) + rng.uniform(-0.25, 0.25, 3),
                         tuple(rng.uniform(-25, 25, 2)), rng.uniform(-30, 30))
             for _ in range(7)] + [floor_pose()]
    save_rig(Rig([Camera(c.name, c.size, c.matrix, c.distortions) for c in truth.cameras]),
             tmp_path / "intrinsics.toml")
    sources = []
    for k, cam in enumerate(truth.cameras):
        folder = tmp_path / f"cam{k}"
        folder.mkdir()
        for f, pose in enumerate(poses):
            cv2.imwrite(str(folder / f"{f:02d}.png"), render_view(cam, CHESS, pose, dpi=120))
        sources += ["--source", str(folder)]
    out = tmp_path / "rig.toml"
    code, text, _ = _run(capsys, "calibrate", "extrinsics", *sources, "--board", CHESS.spec(),
                         "--intrinsics", str(tmp_path / "intrinsics.toml"), "--origin-frame",
                         str(len(poses) - 1), "--out", str(out))
    assert code == 0 and "camera heights above the floor" in text
    rig = load_rig(out)
    assert rig.up_axis == "+z"
    np.testing.assert_allclose([c.position[2] for c in rig.cameras], [1.4, 1.8, 2.2], atol=0.02)
    d_true = np.linalg.norm(truth.cameras[0].position - truth.cameras[2].position)
    assert np.linalg.norm(rig.cameras[0].position - rig.cameras[2].position) == pytest.approx(
        d_true, abs=0.01)


def test_refine_min_visibility_must_be_a_unit_number(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["calibration", "refine", str(tmp_path), "--out", str(tmp_path / "r.toml"),
              "--min-visibility", "1.2"])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and err.count("\n") == 1
    assert "argument --min-visibility: must be between 0 and 1, got 1.2" in err
    assert not (tmp_path / "r.toml").exists()
