"""``iaso process``: every frame of the raw videos again, batch-triangulated and smoothed."""

from __future__ import annotations

import json

import numpy as np
import pytest

from iaso import csvio
from iaso.cli import main

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def processed(demo, demo_rig_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("proc") / "take"
    assert main(["record", "--source", str(demo / "videos" / "cam01.mp4"), "--source",
                 str(demo / "videos" / "cam02.mp4"), "--calibration", str(demo_rig_file),
                 "--out", str(out), "--max-frames", "60", "--no-classify"]) == 0
    before = csvio.read_pose3d(out / "pose3d.csv")
    assert main(["process", str(out)]) == 0
    return out, before


def _jerk(points):
    """Median second difference of the limb joints (m / frame^2)."""
    acc = np.diff(points[:, 11:29], n=2, axis=0)
    return float(np.nanmedian(np.linalg.norm(acc, axis=-1)))


def test_process_rewrites_the_session(processed):
    out, before = processed
    final = csvio.read_pose3d(out / "pose3d.csv")
    raw = csvio.read_pose3d(out / "pose3d_raw.csv")
    assert len(final) == len(raw) == len(before) == 60
    np.testing.assert_allclose(final.time_s, before.time_s, atol=1e-6)
    assert set(final.extra["posture"]) <= {"standing", "sitting", "unknown"}
    assert final.extra["posture"].count("standing") > 50  # the demo subject stands throughout
    assert _jerk(final.points) < 0.7 * _jerk(raw.points)
    # offline smoothing moves points by millimetres, not decimetres
    d = np.linalg.norm(final.points - raw.points, axis=-1)
    assert np.nanmedian(d) < 0.01
    info = json.loads((out / "session.json").read_text())
    assert info["quality"]["processed"]["cutoff_hz"] == 6.0
    assert info["quality"]["reprojection_px"]["limb"]["median"] < 6
    assert not (out / ".process").exists()
    from kinematics.angles import ANGLE_NAMES, joint_angles
    from kinematics.table import read_angles

    angles = read_angles(out / "angles.csv")
    np.testing.assert_allclose(angles.degrees, joint_angles(final.points, "+z"), atol=0.01)
    knee = angles.column("left_knee_flexion_deg")
    assert np.isfinite(knee).all()
    conf = angles.confidence[:, ANGLE_NAMES.index("left_knee_flexion_deg")]
    assert np.median(conf) == 1.0  # two views


def test_process_without_videos_is_refused(processed, tmp_path, capsys):
    out, _ = processed
    copy = tmp_path / "copy"
    copy.mkdir()
    for name in ("session.json", "pose3d.csv"):
        (copy / name).write_bytes((out / name).read_bytes())
    assert main(["process", str(copy)]) == 2
    assert "cam0.mp4: raw video missing" in capsys.readouterr().err


def test_a_phone_video_is_processed_in_step_with_its_rows(demo, tmp_path):
    """#20's phone case end to end: the demo's first 60 frames (half size) as a phone writes
    them at 60 fps, an edit list hiding the first 10. iaso process used to estimate the hidden
    frames too and shift every result by them (its knee angles then correlated 0.03 with the
    truth); now the take's rows and the processed rows are the 50 shown frames, at the same
    times, and the processed 2D landmarks lie where the live ones did, frame by frame."""
    import cv2

    from tests.videos import encoded_video, opencv_frames

    frames = opencv_frames(demo / "videos" / "cam01.mp4")[:60]
    images = [cv2.resize(im, (544, 960))[:, :, ::-1] for im in frames]
    phone = encoded_video(tmp_path / "phone.mp4", first_pts=-10, rate=60,
                          options={"use_editlist": "1"}, images=images)
    out = tmp_path / "take"
    assert main(["record", "--source", str(phone), "--out", str(out), "--no-classify",
                 "-q"]) == 0
    live2d = csvio.read_pose2d(out / "pose2d_cam0.csv")
    live3d = csvio.read_pose3d(out / "pose3d.csv")
    assert main(["process", str(out), "-q"]) == 0
    done2d = csvio.read_pose2d(out / "pose2d_cam0.csv")
    done3d = csvio.read_pose3d(out / "pose3d.csv")
    assert list(live2d.frame) == list(done2d.frame) == list(range(50))
    assert len(live3d) == len(done3d) == 50
    np.testing.assert_allclose(done3d.time_s, live3d.time_s, atol=1e-6)
    np.testing.assert_allclose(done2d.time_s, live2d.time_s, atol=1e-6)
    limbs = slice(11, 29)
    in_step = np.nanmedian(np.abs(done2d.keypoints[:, limbs, :2]
                                  - live2d.keypoints[:, limbs, :2]))
    shifted = np.nanmedian(np.abs(done2d.keypoints[10:, limbs, :2]
                                  - live2d.keypoints[:-10, limbs, :2]))
    assert in_step < 3.0 and in_step < 0.3 * shifted, (in_step, shifted)


def test_process_of_a_take_left_recording_marks_it_interrupted_and_says_what_it_recovered(
        processed, tmp_path, capsys):
    """A killed take's session.json still says "recording" (no writer holds its lock): it
    used to stay so for ever, even after a successful iaso process."""
    out, _ = processed
    copy = tmp_path / "killed"
    copy.mkdir()
    for name in ("cam0.mp4", "cam1.mp4", "pose2d_cam0.csv", "pose2d_cam1.csv", "pose3d.csv"):
        (copy / name).write_bytes((out / name).read_bytes())
    info = json.loads((out / "session.json").read_text())
    info["status"] = "recording"
    info.pop("status_reason", None)
    (copy / "session.json").write_text(json.dumps(info))
    capsys.readouterr()
    assert main(["process", str(copy)]) == 0
    cap = capsys.readouterr()
    assert f"processed {copy}: 60 frames recovered from an interrupted take" in cap.out
    assert f"{copy}: the take was interrupted" in cap.err and "marked interrupted" in cap.err
    after = json.loads((copy / "session.json").read_text())
    assert after["status"] == "interrupted"
    assert "found still recording with no writer" in after["status_reason"]
    assert after["quality"]["processed"]["recovered"]["frames_3d"] == 60
    assert after["quality"]["processed"]["recovered"]["video_frames"] == [60, 60]
    assert len(csvio.read_pose3d(copy / "pose3d.csv")) == 60
    assert not (copy / "session.json.tmp").exists() and not (copy / ".process").exists()


def test_process_with_another_calibration_triangulates_with_it(processed, demo_rig_file,
                                                               tmp_path, capsys):
    import shutil

    from calibration.toml_io import load_rig, save_rig

    out, _ = processed
    take = tmp_path / "take"
    shutil.copytree(out, take)
    # The same rig in a world moved by T: the triangulated points move by T (the algebraic
    # DLT is not exactly translation invariant: tens of micrometres, and a few views kept or
    # left out differently at the thresholds).
    T = np.array([0.5, -0.2, 0.1])
    rig = load_rig(demo_rig_file)
    for cam in rig.cameras:
        cam.translation = cam.translation - cam.rotation_matrix @ T
    moved = save_rig(rig, tmp_path / "moved.toml")
    assert main(["process", str(take), "--calibration", str(moved)]) == 0
    raw = csvio.read_pose3d(take / "pose3d_raw.csv")
    ref = csvio.read_pose3d(out / "pose3d_raw.csv")
    d = np.linalg.norm(raw.points - ref.points - T, axis=-1)
    d = d[np.isfinite(d)]
    assert d.size > 1000 and np.median(d) < 1e-4 and np.mean(d < 1e-3) > 0.98
    info = json.loads((take / "session.json").read_text())
    stored = {c["name"]: c for k, c in info["calibration"].items() if k.startswith("cam_")}
    np.testing.assert_allclose(stored["cam01"]["translation"],
                               rig.cameras[rig.names.index("cam01")].translation)
    # a calibration without the session's cameras is refused, the session left as it was
    other = load_rig(demo_rig_file).subset([1, 2, 3])
    save_rig(other, tmp_path / "other.toml")
    capsys.readouterr()
    assert main(["process", str(take), "--calibration", str(tmp_path / "other.toml")]) == 2
    assert "2 source(s) but the calibration has 3 cameras (cam02, cam03, cam04)" in \
        capsys.readouterr().err
    np.testing.assert_allclose(csvio.read_pose3d(take / "pose3d_raw.csv").points, raw.points)
    assert main(["process", str(take), "--calibration-cameras", "cam02,cam03"]) == 2
    assert "--calibration-cameras needs --calibration" in capsys.readouterr().err


def test_process_with_the_heavy_pose_model(processed, heavy_model, tmp_path):
    """``--pose-model heavy`` re-runs MediaPipe's heavy model: the session's 2D landmarks
    are then the heavy model's of the session's own videos, and session.json says which
    model made them."""
    import shutil

    from capture.pose import PoseSettings, estimate_video
    from iaso.session import pose2d_name, video_name

    out, _ = processed
    take = tmp_path / "take"
    shutil.copytree(out, take)
    info = json.loads((take / "session.json").read_text())
    assert info["settings"]["pose_model"] == "full"
    full = csvio.read_pose2d(take / pose2d_name(0)).keypoints
    assert main(["process", str(take), "--pose-model", heavy_model]) == 0
    info = json.loads((take / "session.json").read_text())
    assert info["quality"]["processed"]["pose_model"] == "heavy"
    got = csvio.read_pose2d(take / pose2d_name(0)).keypoints
    want = estimate_video(take / video_name(0), PoseSettings(model=heavy_model)).keypoints
    np.testing.assert_allclose(got, want, atol=1e-4)
    assert np.nanmedian(np.abs(got[..., :2] - full[..., :2])) > 0.1  # not the full model's


def _strided_video(src, dst, first: int, stride: int, n: int) -> None:
    """Every ``stride``-th frame of ``src`` from ``first`` (n frames) as a video at
    60 / stride fps: one camera of a slower rig."""
    from capture.video import VideoWriter
    from iaso.videofile import VideoFileSource

    fps = 60.0 / stride
    with VideoFileSource(str(src), 0) as vs, VideoWriter(dst, vs.size, fps, crf=18) as vw:
        k = 0
        while (frame := vs.read()) is not None and k < n:
            if frame.index >= first and (frame.index - first) % stride == 0:
                vw.write(frame.image, k / fps, channels=frame.channels)
                k += 1


@pytest.fixture(scope="module")
def unsynchronised(demo, tmp_path_factory):
    """Two 20 fps cameras exposing 1/60 s apart (cam01's frames 0, 3, 6... and cam02's
    1, 4, 7... of the 60 fps demo), and cam02's 0, 3, 6... for the synchronised pair."""
    folder = tmp_path_factory.mktemp("unsync")
    videos = demo / "videos"
    n = 30
    _strided_video(videos / "cam01.mp4", folder / "a.mp4", 0, 3, n)
    _strided_video(videos / "cam02.mp4", folder / "b_late.mp4", 1, 3, n)
    _strided_video(videos / "cam02.mp4", folder / "b_sync.mp4", 0, 3, n)
    return folder


def test_process_aligns_unsynchronised_cameras_in_time(unsynchronised, demo_rig_file,
                                                       tmp_path):
    videos = unsynchronised

    def session(name: str, second: str, late_s: float) -> np.ndarray:
        out = tmp_path / name
        assert main(["record", "--source", str(videos / "a.mp4"), "--source",
                     str(videos / second), "--calibration", str(demo_rig_file),
                     "--calibration-cameras", "cam01,cam02", "--out", str(out),
                     "--no-classify", "--no-smooth"]) == 0
        info = json.loads((out / "session.json").read_text())
        info["sources"][1]["video_start_s"] += late_s  # what live capture times would say
        (out / "session.json").write_text(json.dumps(info))
        assert main(["process", str(out)]) == 0
        q = json.loads((out / "session.json").read_text())["quality"]["processed"]
        return csvio.read_pose3d(out / "pose3d.csv").points, q["time_alignment"]

    ref, timing = session("sync", "b_sync.mp4", 0.0)
    assert timing["views_moved_to_instant"] == [0, 0]  # synchronised: nothing moved
    as_paired, _ = session("unaligned", "b_late.mp4", 0.0)  # times claim synchronised
    aligned, timing = session("aligned", "b_late.mp4", 1 / 60)
    assert timing["camera_offsets_ms"] == [0.0, pytest.approx(16.67, abs=0.01)]
    d = {k: _body_distance(v, ref) for k, v in (("as paired", as_paired), ("aligned", aligned))}
    # measured, body landmarks from the synchronised pair: median 1.01 -> 0.71 cm, p90 4.2 ->
    # 3.0 cm (raw triangulation: median 1.38 -> 0.82 cm); the demo's body moves at 0.8 m/s
    # (median), 1.3 cm in 1/60 s. What is left is MediaPipe's own frame-to-frame jitter.
    assert np.nanmedian(d["aligned"]) < 0.8 * np.nanmedian(d["as paired"])
    assert np.nanpercentile(d["aligned"], 90) < 0.85 * np.nanpercentile(d["as paired"], 90)


def _body_distance(a, b):
    """Distance (F-1, 22) of the shoulders-to-feet landmarks, the first instant left out
    (a late camera has no frame before it)."""
    return np.linalg.norm(a - b, axis=-1)[1:, 11:33]


def test_live_3d_aligns_unsynchronised_cameras_too(unsynchronised, demo_rig_file):
    """`iaso record`'s per-instant 3D moves a late camera's view back from its previous
    frame (no waiting), as ``iaso process`` does."""
    from calibration.toml_io import load_rig
    from capture.fusion import match_rig
    from capture.pipeline import Pipeline, PipelineSettings

    rig = match_rig(load_rig(demo_rig_file), ["a", "b"], ["cam01", "cam02"])
    raw = {}
    for name, second, late_s in (("sync", "b_sync.mp4", 0.0), ("as paired", "b_late.mp4", 0.0),
                                 ("aligned", "b_late.mp4", 1 / 60)):
        rows = []
        settings = PipelineSettings(smooth=False, classify=False, write_video=False,
                                    time_offsets_s=(0.0, late_s))
        Pipeline([str(unsynchronised / "a.mp4"), str(unsynchronised / second)], rig=rig,
                 settings=settings, listeners=[lambda inst, rows=rows: rows.append(
                     inst.pose3d.points)]).run()
        raw[name] = np.stack(rows)
    d = {k: _body_distance(raw[k], raw["sync"]) for k in ("as paired", "aligned")}
    # measured (per-instant triangulation, unsmoothed): median 1.41 -> 0.83 cm, p90 24.8 ->
    # 20.5 cm (the p90 is the per-instant triangulation's own outliers, as in the first test)
    assert np.nanmedian(d["aligned"]) < 0.75 * np.nanmedian(d["as paired"])
