"""Every figure of the calibration issue's closing note, measured on the real recordings.

Run: ``.venv/bin/python scripts/calibration_report.py`` (needs ../shared/data and the pose2sim
demo; about a minute). Each block prints ours next to the reference it is judged against.
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from calibration.boards import parse_board  # noqa: E402
from calibration.detection import detect_frames  # noqa: E402
from calibration.extrinsics import calibrate_extrinsics  # noqa: E402
from calibration.frames import FrameSource  # noqa: E402
from calibration.importers import (  # noqa: E402
    caliscope,
    qualisys,
    temugeb,
)
from calibration.intrinsics import calibrate_intrinsics  # noqa: E402
from calibration.poses import fit_rigid  # noqa: E402
from iaso.paths import SHARED_DATA as DATA  # noqa: E402


def detections(board, spec):
    with FrameSource(spec) as src:
        return detect_frames(board, src, spec)


def opencv_own(board, paths):
    """OpenCV's stereo_calib sample recipe: findChessboardCorners + cornerSubPix 11x11."""
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.01)
    out = []
    for p in paths:
        g = cv2.imread(str(p), cv2.IMREAD_GRAYSCALE)
        _, c = cv2.findChessboardCorners(g, board.corner_grid, cv2.CALIB_CB_ADAPTIVE_THRESH
                                         | cv2.CALIB_CB_NORMALIZE_IMAGE)
        out.append(cv2.cornerSubPix(g, c, (11, 11), (-1, -1), crit))
    return out


def k4(K):
    return f"fx {K[0, 0]:.1f} fy {K[1, 1]:.1f} cx {K[0, 2]:.1f} cy {K[1, 2]:.1f}"


def opencv_stereo() -> None:
    print("== opencv_stereo (9x6, 13 pairs, 640x480)")
    board = parse_board("chessboard:9x6:25")
    folder = DATA / "opencv_stereo"
    sides = {s: sorted(folder.glob(f"{s}*.jpg")) for s in ("left", "right")}
    obj = [board.object_points().astype(np.float32)] * 13
    ref, cams, found = {}, [], []
    for s, paths in sides.items():
        pts = opencv_own(board, paths)
        rms, K, D, _, _ = cv2.calibrateCamera(obj, pts, (640, 480), None, None)
        ref[s] = (pts, K, D)
        f = detections(board, str(folder / f"{s}*.jpg"))
        r = calibrate_intrinsics(board, f.detections, name=s, drop_blurred=False)
        found.append(f)
        cams.append(r.camera)
        print(f"  {s}: ours RMS {r.rms_px:.3f} px ({len(r.view_names)} views, "
              f"{len(r.dropped)} dropped) {k4(r.camera.matrix)}")
        print(f"  {s}: OpenCV calibrateCamera, all 13 views: RMS {rms:.3f} px {k4(K)}")
    (pl, K1, D1), (pr, K2, D2) = ref["left"], ref["right"]
    rms, *_, T, _, _ = cv2.stereoCalibrate(obj, pl, pr, K1, D1, K2, D2, (640, 480),
                                           flags=cv2.CALIB_FIX_INTRINSIC)
    res = calibrate_extrinsics(board, [f.by_frame() for f in found], cams)
    ours = float(np.sqrt(np.mean(res.rms_px**2)))
    b_ours = np.linalg.norm(res.rig.cameras[1].translation) * 1000
    b_ref = np.linalg.norm(T) * 1000  # object points in metres
    print(f"  stereo: ours RMS {ours:.3f} px over {res.n_frames[0]} pairs, baseline "
          f"{b_ours:.2f} mm; OpenCV stereoCalibrate RMS {rms:.3f} px, baseline {b_ref:.2f} mm "
          f"({100 * (b_ours / b_ref - 1):+.2f} %)")


def stereo_chessboard() -> None:
    print("== stereo_chessboard (4x7, 31.9 mm, 1280x720)")
    folder = DATA / "stereo_chessboard"
    board = parse_board("chessboard:4x7:31.9")
    ref = temugeb.read(folder / "reference_result", unit_m=0.01)
    cams, views = [], []
    for k in (0, 1):
        f = detections(board, str(folder / f"frames*/camera{k}_*.png"))
        r = calibrate_intrinsics(board, f.detections, name=f"camera{k}", drop_blurred=False)
        cams.append(r.camera)
        views.append(detections(board, str(folder / f"frames_pair/camera{k}_*.png")).by_frame())
        Q = ref.cameras[k].matrix
        print(f"  camera{k}: {len(r.view_names)} views RMS {r.rms_px:.3f} px, fx "
              f"{r.camera.matrix[0, 0]:.1f} fy {r.camera.matrix[1, 1]:.1f} vs reference "
              f"{Q[0, 0]:.1f} {Q[1, 1]:.1f} ({100 * (r.camera.matrix[0, 0] / Q[0, 0] - 1):+.2f} %,"
              f" {100 * (r.camera.matrix[1, 1] / Q[1, 1] - 1):+.2f} %)")
    res = calibrate_extrinsics(board, views, cams)
    t, t_ref = res.rig.cameras[1].translation, ref.cameras[1].translation
    print(f"  T ours {np.round(t * 100, 2)} cm, reference {np.round(t_ref * 100, 2)} cm, "
          f"difference {np.linalg.norm(t - t_ref) * 100:.2f} cm; RMS {np.round(res.rms_px, 3)} px")


def pose2sim_demo() -> None:
    from capture.samples import fetch_demo

    demo = fetch_demo()
    print("== pose2sim Demo_SinglePerson intrinsics (4x7, 60 mm, 1088x1920)")
    board = parse_board("chessboard:4x7:60")
    reference = qualisys.read(demo / "calibration" / "Calib.qca.txt")
    for cam in reference.cameras:
        f = detections(board, str(demo / "calibration" / "intrinsics" / f"int_{cam.name}_img"))
        Q = cam.matrix
        for label, pp in (("ours (centre fixed)", "auto"), ("ours, free centre", "free")):
            r = calibrate_intrinsics(board, f.detections, name=cam.name, drop_blurred=False,
                                     principal_point=pp)
            K = r.camera.matrix
            print(f"  {cam.name} {label}: {len(r.view_names)} of {f.n_frames} images, RMS "
                  f"{r.rms_px:.3f} px, f {100 * (K[0, 0] / Q[0, 0] - 1):+.2f} % / "
                  f"{100 * (K[1, 1] / Q[1, 1] - 1):+.2f} %, centre ({K[0, 2]:.1f}, {K[1, 2]:.1f})"
                  f" vs ({Q[0, 2]:.1f}, {Q[1, 2]:.1f}): {np.hypot(*(K[:2, 2] - Q[:2, 2])):.1f} px")
        obj = [board.object_points().astype(np.float32)] * len(f.detections)
        rms, K, *_ = cv2.calibrateCamera(obj, [d.corners_px.astype(np.float32)
                                               for d in f.detections], cam.size, None, None)
        print(f"  {cam.name} OpenCV calibrateCamera: RMS {rms:.3f} px, f "
              f"{100 * (K[0, 0] / Q[0, 0] - 1):+.2f} %, centre "
              f"{np.hypot(*(K[:2, 2] - Q[:2, 2])):.1f} px off")


def charuco_4cam() -> None:
    print("== charuco_4cam (ChArUco 4x5, 54 mm, DICT_4X4_1000, inverted; 4 x 111 frames)")
    folder = DATA / "charuco_4cam"
    board = parse_board(str(folder / "charuco.toml"))
    ref = caliscope.read(folder / "camera_array.toml")
    found = [detections(board, str(folder / "calibration" / "extrinsic" / f"cam_{k}.mp4"))
             for k in range(4)]
    cams = []
    for k, f in enumerate(found):
        r = calibrate_intrinsics(board, f.detections, name=f"cam_{k}")
        cams.append(r.camera)
        Q = ref.cameras[k].matrix
        print(f"  cam_{k}: board in {len(f.detections)} frames, {len(r.view_names)} views, RMS "
              f"{r.rms_px:.3f} px, f {r.camera.matrix[0, 0]:.1f} vs caliscope {Q[0, 0]:.1f} / "
              f"{Q[1, 1]:.1f} ({100 * (r.camera.matrix[0, 0] / Q[0, 0] - 1):+.2f} %)")
    res = calibrate_extrinsics(board, [f.by_frame() for f in found], cams)
    ours = np.array([c.position for c in res.rig.cameras])
    theirs = np.array([c.position for c in ref.cameras])
    R, t = fit_rigid(ours, theirs)
    resid = np.linalg.norm(ours @ R.T + t - theirs, axis=1)
    d = np.abs(np.linalg.norm(ours[:, None] - ours[None], axis=-1)
               - np.linalg.norm(theirs[:, None] - theirs[None], axis=-1))
    print(f"  bundle: per-camera RMS {np.round(res.rms_px, 3)} px over {res.n_frames} frames")
    print(f"  camera positions vs caliscope after rigid alignment: {np.round(resid * 100, 2)} cm;"
          f" worst camera-to-camera distance difference {d.max() * 100:.2f} cm")


if __name__ == "__main__":
    logging.basicConfig(level=logging.WARNING, format="%(message)s")
    opencv_stereo()
    stereo_chessboard()
    pose2sim_demo()
    charuco_4cam()
