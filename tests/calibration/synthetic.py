"""Synthetic boards seen by synthetic cameras, with known answers."""

from __future__ import annotations

import cv2
import numpy as np

from calibration.boards import Board
from calibration.detection import Detection
from iaso.rig import Camera, Rig
from tests.rigs import look_at

CHESS = Board("chessboard", 9, 6, 0.05)
CHARUCO = Board("charuco", 5, 7, 0.06, 0.045, "DICT_4X4_1000")


def floor_rig(n: int = 3, distortion: bool = True) -> Rig:
    """``n`` 1280x720 cameras 2-3 m from the origin, 1.4-2.2 m high, looking at the floor
    in front of them (world Z up, origin on the floor)."""
    cams = []
    for i in range(n):
        a = 2 * np.pi * i / n * 0.45 - 0.5  # spread over ~160 degrees, so boards face all
        pos = (2.5 * np.cos(a), 2.5 * np.sin(a), 1.4 + 0.4 * i)
        r, t = look_at(pos, (0.2, 0.1, 0.6))
        f = 950.0 + 30 * i
        K = np.array([[f, 0, 640 + 4 * i], [0, f, 360 - 2 * i], [0, 0, 1]])
        d = np.array([-0.12, 0.06, 0.0005, -0.0005, 0.0]) if distortion else np.zeros(5)
        cams.append(Camera(f"cam{i}", (1280, 720), K, d, r, t))
    return Rig(cams, world_frame="synthetic floor", up_axis="+z")


def facing_pose(rig: Rig, centre, tilt_deg=(0.0, 0.0), spin_deg: float = 0.0):
    """Board -> world pose (R, t): board centred at ``centre``, printed side towards the
    mean camera position, tilted and spun by the given angles."""
    board_size = np.array([0.3, 0.25])
    mean_cam = np.mean([c.position for c in rig.cameras], axis=0)
    z = np.asarray(centre, float) - mean_cam  # into the board: away from the cameras
    z /= np.linalg.norm(z)
    x = np.cross([0.0, 0.0, 1.0], z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.stack([x, y, z], axis=1)
    tilt = cv2.Rodrigues(np.radians([tilt_deg[0], tilt_deg[1], spin_deg]))[0]
    R = R @ tilt
    t = np.asarray(centre, float) - R[:, :2] @ (board_size / 2)
    return R, t


def floor_pose(spin_deg: float = 20.0, origin=(0.1, -0.2)):
    """A board lying on the floor printed side up: its z (into the board) is world -Z."""
    a = np.radians(spin_deg)
    R = np.array([[np.cos(a), np.sin(a), 0.0], [np.sin(a), -np.cos(a), 0.0], [0.0, 0.0, -1.0]])
    return R, np.array([origin[0], origin[1], 0.0])


def observe(rig: Rig, board: Board, poses, noise_px: float = 0.0, seed: int = 0):
    """Per camera, frame -> Detection of the board at each pose (board -> world)."""
    rng = np.random.default_rng(seed)
    obj = board.object_points()
    views = [dict() for _ in rig.cameras]
    for f, (R, t) in enumerate(poses):
        X = obj @ R.T + t
        for k, cam in enumerate(rig.cameras):
            if np.dot(cam.position - t, R[:, 2]) >= 0 or (cam.depth(X) <= 0.1).any():
                continue  # printed side not towards this camera
            px = cam.project(X) + rng.normal(0, noise_px, (len(obj), 2))
            inside = ((px >= 0) & (px < np.array(cam.size) - 1)).all(axis=1)
            if inside.sum() < 6:
                continue
            ids = np.flatnonzero(inside) if board.kind == "charuco" else None
            if ids is None:
                if not inside.all():
                    continue
                ids = np.arange(len(obj))
            views[k][f] = Detection(f, f"synthetic {f}", ids, px[ids], cam.size, 100.0)
    return views


def render_view(cam: Camera, board: Board, pose, dpi: int = 200) -> np.ndarray:
    """A BGR image of the printed board at ``pose`` (board -> world) through ``cam``
    (pinhole; distortion ignored, so give an undistorted camera), grey background."""
    from calibration.boards import render_board

    page = render_board(board, dpi=dpi)
    px_per_m = round(board.square_m * dpi / 0.0254) / board.square_m
    margin = max(round(board.square_m * px_per_m / 2), round(0.008 * px_per_m))
    # page pixel -> board metres (the pattern starts one margin in; corner 0 one square in
    # for chessboards is at (square, square) of the pattern, origin of the board frame)
    offset = board.square_m if board.kind == "chessboard" else 0.0
    P = np.array([[1 / px_per_m, 0, -margin / px_per_m - offset],
                  [0, 1 / px_per_m, -margin / px_per_m - offset], [0, 0, 1]])
    R, t = pose
    Rc, tc = cam.rotation_matrix, cam.translation
    Rcb, tcb = Rc @ R, Rc @ t + tc  # board -> camera
    H = cam.matrix @ np.column_stack([Rcb[:, 0], Rcb[:, 1], tcb]) @ P
    out = cv2.warpPerspective(page, H, cam.size, flags=cv2.INTER_AREA, borderValue=110)
    return cv2.cvtColor(out, cv2.COLOR_GRAY2BGR)
