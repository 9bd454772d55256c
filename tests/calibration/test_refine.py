"""Rig refinement (`calibration.refine`) and ``iaso calibration refine`` on a synthetic rig with
known answers: cameras turned (and a principal point moved) by a known amount are put back
from noisy synthetic detections; bad inputs give one clear error."""

from __future__ import annotations

from dataclasses import replace

import cv2
import numpy as np
import pytest

from calibration.refine import RigRefineSettings, refine_rig
from calibration.toml_io import load_rig, save_rig
from iaso import csvio
from iaso.cli import main
from iaso.errors import CalibrationError, UsageError
from iaso.rig import Camera, Rig
from iaso.session import SessionInfo, SourceInfo, pose2d_name, write_session_info
from tests.rigs import ring_rig
from tests.triangulation.synthetic import moving_person, observe

N_FRAMES = 40


def _angle_deg(a: Camera, b: Camera) -> float:
    return float(np.degrees(np.linalg.norm(cv2.Rodrigues(
        a.rotation_matrix @ b.rotation_matrix.T)[0])))


def _turned(cam: Camera, turn_deg, shift_pp_px=(0.0, 0.0)) -> Camera:
    """The camera turned about its centre by ``turn_deg`` (a rotation vector in degrees)."""
    R = cv2.Rodrigues(np.radians(np.asarray(turn_deg, float)))[0] @ cam.rotation_matrix
    K = cam.matrix.copy()
    K[:2, 2] += shift_pp_px
    return Camera(cam.name, cam.size, K, cam.distortions, cv2.Rodrigues(R)[0].ravel(),
                  -R @ cam.position)


@pytest.fixture(scope="module")
def scene():
    """True rig, true points (F, 33, 3) and keypoints with 1 px noise."""
    rig = ring_rig(4)
    truth = moving_person(N_FRAMES, seed=3)
    kp = observe(rig, truth)
    kp[..., :2] += np.random.default_rng(1).normal(0.0, 1.0, kp[..., :2].shape)
    return rig, truth, kp


@pytest.fixture(scope="module")
def turned(scene):
    """The rig with every camera turned by 0.3-0.5 deg (10-15 px in the image)."""
    rig = scene[0]
    turns = [(0.3, -0.2, 0.25), (-0.2, 0.3, 0.0), (0.25, 0.1, -0.2), (0.0, -0.3, 0.2)]
    return replace(rig, cameras=[_turned(c, t) for c, t in zip(rig.cameras, turns,
                                                                strict=True)])


def test_turned_cameras_are_put_back(scene, turned):
    rig, truth, kp = scene
    before = [_angle_deg(a, b) for a, b in zip(turned.cameras, rig.cameras, strict=True)]
    assert min(before) > 0.3
    res = refine_rig(turned, kp)
    after = [_angle_deg(a, b) for a, b in zip(res.rig.cameras, rig.cameras, strict=True)]
    # known up to the near-gauge of a common scene shift that each camera turns after
    assert max(after) < 0.15 and sum(after) < 0.3 * sum(before)  # measured 0.10 deg, 0.20
    assert res.position_change_m.max() < 0.003  # the centres hold the world frame
    np.testing.assert_array_equal(res.principal_point_change_px, 0.0)
    assert res.before_px[:, 0].max() > 5.0  # measured 2.6, 5.4, 4.0, 1.6 px
    assert (res.after_px[:, 0] < 1.3).all() and (res.after_px[:, 1] < 2.2).all()  # the noise
    assert (res.n_views == N_FRAMES * 22).all() and res.n_frames == N_FRAMES

    def point_error(r: Rig) -> float:
        return float(np.median(np.linalg.norm(r.triangulate(kp[..., :2]) - truth, axis=-1)))

    assert point_error(res.rig) < point_error(rig) + 0.001 < point_error(turned)
    assert res.rig.world_frame == rig.world_frame and res.rig.up_axis == "+z"
    assert len(res.report()) == 4 and "cam0: 880 views" in res.report()[0]


def test_a_moved_principal_point_is_found(scene):
    rig, _, kp = scene
    cams = list(rig.cameras)
    cams[2] = _turned(cams[2], (0.0, 0.0, 0.0), (8.0, -6.0))
    res = refine_rig(replace(rig, cameras=cams), kp, RigRefineSettings(principal_point=True))
    np.testing.assert_allclose(res.principal_point_change_px[2], (-8.0, 6.0), atol=1.5)
    assert np.abs(res.principal_point_change_px[[0, 1, 3]]).max() < 1.5
    assert res.rotation_change_deg.max() < 0.05


def test_clean_rig_stays_put(scene):
    rig, _, kp = scene
    res = refine_rig(rig, kp)
    # 1 px of noise on 880 views a camera: measured <= 0.034 deg
    assert res.rotation_change_deg.max() < 0.06 and res.position_change_m.max() < 0.001


def test_bad_inputs_are_refused(scene):
    rig, _, kp = scene
    with pytest.raises(CalibrationError, match="at least 3 cameras"):
        refine_rig(rig.subset([0, 1]), kp[:2])
    with pytest.raises(ValueError, match="keypoints must have shape"):
        refine_rig(rig, kp[:3])
    with pytest.raises(CalibrationError, match=r"only 5 frames .* need 10"):
        refine_rig(rig, kp[:, :5])
    hidden = kp.copy()
    hidden[3, 4:] = np.nan  # cam3 sees 4 frames: 88 views
    with pytest.raises(CalibrationError, match=r"too few landmark views .*cam3 88"):
        refine_rig(rig, hidden)
    with pytest.raises(UsageError, match="min_views must be >= 3"):
        RigRefineSettings(min_views=2)
    with pytest.raises(UsageError, match="position_prior_m must be positive"):
        RigRefineSettings(position_prior_m=0)
    with pytest.raises(UsageError, match="min_visibility"):
        RigRefineSettings(min_visibility=1.5)


def _write_pose2d(path, keypoints, fps=30.0, start_s=0.0) -> None:
    with csvio.CsvWriter(path, csvio.pose2d_columns()) as w:
        for f, k in enumerate(keypoints):
            w.write(csvio.pose2d_row(f, start_s + f / fps, k))


def test_cli_refines_from_pose2d_files(scene, turned, tmp_path, capsys):
    rig, _, kp = scene
    cal = save_rig(turned, tmp_path / "turned.toml")
    files = []
    for c in range(4):
        files.append(tmp_path / f"pose2d_cam{c}.csv")
        _write_pose2d(files[-1], kp[c])
    out = tmp_path / "refined.toml"
    assert main(["calibration", "refine", *map(str, files), "--calibration", str(cal),
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "wrote" in text and "cam3: 880 views" in text
    refined = load_rig(out)
    expected = refine_rig(load_rig(cal), kp).rig  # the CSV round trip keeps 8 digits
    for a, b in zip(refined.cameras, expected.cameras, strict=True):
        assert _angle_deg(a, b) < 1e-3
    assert max(_angle_deg(a, b) for a, b in zip(refined.cameras, rig.cameras,
                                                strict=True)) < 0.15


def test_cli_reads_sessions_by_camera_name(scene, turned, tmp_path, capsys):
    _, _, kp = scene
    cal = save_rig(turned, tmp_path / "turned.toml")
    folder = tmp_path / "take"
    folder.mkdir()
    order = [2, 0, 3, 1]  # the session lists the cameras in another order than the rig
    sources = [SourceInfo(i, f"cam{c}", "video", f"cam{c}.mp4", 30.0, 1280, 720,
                          N_FRAMES) for i, c in enumerate(order)]
    write_session_info(folder, SessionInfo(sources, "multi", "synthetic", "+z", 0.0, "",
                                           status="complete"))
    for i, c in enumerate(order):  # each camera's clock a little off the others
        _write_pose2d(folder / pose2d_name(i), kp[c], start_s=0.004 * i)
    out = tmp_path / "refined.toml"
    assert main(["calibration", "refine", str(folder), "--calibration", str(cal),
                 "--out", str(out), "--frames", ":30"]) == 0
    assert "refined on 30 of 30 frames" in capsys.readouterr().out
    expected = refine_rig(turned, kp[:, :30]).rig
    for a, b in zip(load_rig(out).cameras, expected.cameras, strict=True):
        assert _angle_deg(a, b) < 1e-3


def test_cli_errors_are_one_line(scene, turned, tmp_path, capsys):
    _, _, kp = scene
    cal = save_rig(turned, tmp_path / "turned.toml")
    pair = save_rig(turned.subset([0, 1]), tmp_path / "pair.toml")
    files = []
    for c in range(4):
        files.append(str(tmp_path / f"p{c}.csv"))
        _write_pose2d(files[-1], kp[c, :6])
    out = str(tmp_path / "o.toml")
    cases = [
        ([*files[:2], "--calibration", str(pair)], "needs 3 or more cameras"),
        ([*files[:3], "--calibration", str(cal)], "give one pose2d CSV per camera"),
        ([*files, "--calibration", str(cal)], "only 6 frames"),
        ([*files, "--calibration", str(cal), "--frames", "a:b"], "--frames must be A:B"),
        ([str(tmp_path), files[0], "--calibration", str(cal)], "not both"),
        ([str(tmp_path), "--calibration", str(cal)], "not a session folder"),
    ]
    for argv, message in cases:
        assert main(["calibration", "refine", *argv, "--out", out]) == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1, err
