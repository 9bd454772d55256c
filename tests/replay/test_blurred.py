"""``iaso export video --blur-faces`` on a real take: the pose2sim demo's cam01 recorded by
``iaso record`` (MediaPipe's own landmarks), its video written again with the face hidden.

The demo's face is already pixelated by its publishers, which makes the change inside the
face smaller than on a real face; it is still large, and every frame far from the face stays
the source's within the re-encoding's noise.
"""

from __future__ import annotations

import csv
import shutil
import stat

import cv2
import numpy as np
import pytest

from iaso import csvio
from iaso.cli import main
from iaso.videofile import VideoFileSource
from replay.faces import FACE, FaceTrack

pytestmark = pytest.mark.slow
FPS = 60.0  # the demo's


@pytest.fixture(scope="module")
def take(demo, tmp_path_factory):
    out = tmp_path_factory.mktemp("blur") / "take"
    assert main(["record", "--source", str(demo / "videos" / "cam01.mp4"), "--out", str(out),
                 "--no-classify", "-q"]) == 0
    return out


def _frames(path):
    images, times = [], []
    with VideoFileSource(str(path), 0) as src:
        while (f := src.read()) is not None:
            images.append(f.image)
            times.append(f.time_s)
    return images, np.array(times)


@pytest.fixture(scope="module")
def exported(take, tmp_path_factory):
    out = tmp_path_factory.mktemp("shared")
    assert main(["export", "video", str(take), "--out", str(out), "--blur-faces"]) == 0
    return out / "cam0_faces_blurred.mp4"


def _outside(shape, box, margin):
    x0, y0, x1, y1 = np.round(box).astype(int)
    keep = np.ones(shape[:2], bool)
    keep[max(0, y0 - margin):y1 + margin, max(0, x0 - margin):x1 + margin] = False
    return keep


def test_the_face_is_hidden_and_nothing_else_changes_frame_for_frame(take, exported, tmp_path):
    src, t_src = _frames(take / "cam0.mp4")
    out, t_out = _frames(exported)
    assert len(out) == len(src) == 100  # the demo's 100 frames, no more, no less
    np.testing.assert_allclose(t_out, t_src, atol=1e-6)
    assert stat.S_IMODE(exported.stat().st_mode) == 0o600
    table = csvio.read_pose2d(take / "pose2d_cam0.csv")
    assert list(table.frame) == list(range(100))
    track = FaceTrack.from_keypoints(table.frame, table.keypoints, FPS)
    changed, sharpness, far_mean, far_p99 = [], [], [], []
    for i, (a, b) in enumerate(zip(src, out, strict=True)):
        box, how = track.box(i)
        assert how == "face"
        face = table.keypoints[i, list(FACE), :2]  # the landmarks' own extent
        (fx0, fy0), (fx1, fy1) = np.floor(face.min(0)).astype(int), np.ceil(face.max(0)).astype(int)
        a16, b16 = a.astype(np.int16), b.astype(np.int16)
        changed.append(np.abs(a16 - b16)[fy0:fy1, fx0:fx1].mean())
        x0, y0, x1, y1 = np.round(box).astype(int)
        grey = [cv2.cvtColor(im, cv2.COLOR_RGB2GRAY)[y0:y1, x0:x1] for im in (a, b)]
        lap = [cv2.Laplacian(g, cv2.CV_64F).var() for g in grey]
        sharpness.append(lap[1] / lap[0])
        diff = np.abs(a16 - b16).max(axis=-1)[_outside(a.shape, box, x1 - x0)]
        far_mean.append(diff.mean())
        far_p99.append(np.percentile(diff, 99))
    # measured: change inside the landmarks >= 9.7 levels (median 17.7); detail (Laplacian
    # variance) left in the box <= 20 % (median 7 %); a box's width away from it: mean
    # difference <= 2.3 levels, 99th percentile <= 7 (H.264 at CRF 18 on a compressed source)
    assert min(changed) > 6 and np.median(changed) > 12
    assert max(sharpness) < 0.3 and np.median(sharpness) < 0.12
    assert max(far_mean) < 3.0 and max(far_p99) <= 10


def _copy_without_rows(take, tmp_path, drop):
    copy = tmp_path / "take"
    shutil.copytree(take, copy)
    path = copy / "pose2d_cam0.csv"
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    path.write_text("\n".join(",".join(r) for r in [rows[0], *(
        r for r in rows[1:] if int(r[0]) not in drop)]) + "\n")
    return copy


def test_frames_without_landmarks_are_bridged_held_or_hidden_whole(take, tmp_path, capsys):
    # no face for the first 0.75 s (45 frames) and for 20 frames (1/3 s) mid-take
    copy = _copy_without_rows(take, tmp_path, set(range(45)) | set(range(60, 80)))
    out = tmp_path / "shared"
    assert main(["export", "video", str(copy), "--out", str(out), "--blur-faces"]) == 0
    said = capsys.readouterr().out
    # 0..14 too far from any face (more than 0.5 s), 15..44 held, 60..79 bridged
    assert "100 frames, 35 from their face landmarks, 20 bridged between two faces, 30 from " \
           "a face nearby, 15 hidden whole (no face known near)" in said
    src, _ = _frames(take / "cam0.mp4")
    got, _ = _frames(out / "cam0_faces_blurred.mp4")
    assert len(got) == 100
    truth = csvio.read_pose2d(take / "pose2d_cam0.csv").keypoints
    for i in (0, 14):  # hidden whole: the far background changes too
        assert np.abs(src[i].astype(float) - got[i]).mean() > 8
    for i in (30, 70):  # held and bridged: the true face (every row's landmarks) is hidden
        face = truth[i, list(FACE), :2]
        (fx0, fy0), (fx1, fy1) = face.min(0).astype(int), face.max(0).astype(int)
        assert np.abs(src[i][fy0:fy1, fx0:fx1].astype(float)
                      - got[i][fy0:fy1, fx0:fx1]).mean() > 6


def test_no_landmarks_no_flag_or_a_wrong_camera_are_one_line_and_write_nothing(
        take, tmp_path, capsys):
    out = tmp_path / "shared"
    assert main(["export", "video", str(take), "--out", str(out)]) == 2
    assert "needs --blur-faces" in capsys.readouterr().err
    assert main(["export", "video", str(take), "--out", str(out), "--blur-faces",
                 "--camera", "3"]) == 2
    assert "--camera 3: " in capsys.readouterr().err
    copy = tmp_path / "take"
    shutil.copytree(take, copy)
    (copy / "pose2d_cam0.csv").unlink()
    assert main(["export", "video", str(copy), "--out", str(out), "--blur-faces"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].endswith("pose2d_cam0.csv: no face landmarks for camera 0, "
                                             "so its faces cannot be found (run 'iaso process' "
                                             "on the session)")
    assert not out.exists()
