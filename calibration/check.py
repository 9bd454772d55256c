"""Is a calibration still good? Reproject a board the cameras see now.

With two or more cameras the board corners are triangulated with the calibration and
(1) reprojected into each camera (error in px) and (2) compared with the board's true shape
by a rigid fit (error in mm): a rig that moved shows both. With one camera the board pose
comes from PnP (so only the intrinsics are tested) and the pixel error is converted to mm
at the board's distance.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import numpy.typing as npt
from scipy.spatial.transform import Rotation

from calibration.boards import Board
from calibration.detection import Detection
from calibration.poses import fit_rigid
from iaso.errors import CalibrationError
from iaso.rig import Rig

FloatArray = npt.NDArray[np.float64]


@dataclass
class CheckResult:
    """How well the calibration explains the board seen now.

    Attributes
    ----------
    rms_px : ndarray of shape (C,)
        Reprojection RMS per camera (NaN where the camera saw no usable board).
    rms_mm : ndarray of shape (C,)
        The same errors as distances at the board (px x depth / focal length).
    n_frames : ndarray of shape (C,)
    board_rms_mm : float
        RMS distance between the triangulated corners and the rigidly fitted board model
        (one camera: the pixel error at the board's distance).
    square_error_pct : float
        Mean triangulated square size relative to the board's (NaN with one camera).
    n_views : int
        Frames used.
    """

    rms_px: FloatArray
    rms_mm: FloatArray
    n_frames: npt.NDArray[np.int64]
    board_rms_mm: float
    square_error_pct: float
    n_views: int

    def worst_px(self) -> float:
        return float(np.nanmax(self.rms_px))


def check_calibration(rig: Rig, board: Board,
                      views: list[dict[int, Detection]]) -> CheckResult:
    """Reprojection and shape errors of ``board`` seen in ``views`` (per camera,
    frame -> detection, synchronised)."""
    _check_inputs(rig, views)
    if len(rig) == 1:
        return _check_single(rig, board, views[0])
    frames = [f for f in sorted(set().union(*views)) if sum(f in v for v in views) >= 2]
    if not frames:
        raise CalibrationError("check: no frame shows the board to two cameras at once "
                               "(are the sources synchronised and the board visible?)")
    obj = board.object_points()
    sq = np.zeros(len(rig))
    sq_mm = np.zeros(len(rig))
    cnt = np.zeros(len(rig))
    focal = np.array([c.matrix[[0, 1], [0, 1]].mean() for c in rig.cameras])
    nfr = np.zeros(len(rig), int)
    shape_sq, shape_n, scales = 0.0, 0, []
    for f in frames:
        pts = np.full((len(rig), board.n_corners, 2), np.nan)
        for k, v in enumerate(views):
            if f in v:
                pts[k, v[f].ids] = v[f].corners_px
        X = rig.triangulate(pts)
        ok = np.isfinite(X).all(axis=1) & (np.isfinite(pts[..., 0]).sum(axis=0) >= 2)
        if ok.sum() < 4:
            continue
        err = rig.reprojection_error(np.where(ok[:, None], X, np.nan), pts)
        seen = np.isfinite(err)
        sq += (np.where(seen, err, 0.0) ** 2).sum(axis=1)
        depth = np.stack([c.depth(np.where(ok[:, None], X, 0.0)) for c in rig.cameras])
        err_mm = err * depth / focal[:, None] * 1000
        sq_mm += (np.where(seen, err_mm, 0.0) ** 2).sum(axis=1)
        cnt += seen.sum(axis=1)
        nfr += seen.any(axis=1)
        R, t = fit_rigid(obj[ok], X[ok])
        shape_sq += float(((X[ok] - (obj[ok] @ R.T + t)) ** 2).sum())
        shape_n += int(ok.sum())
        scales.append(_square_scale(board, X, ok))
    if shape_n == 0:
        raise CalibrationError("check: no frame had 4+ corners seen by two cameras")
    with np.errstate(invalid="ignore"):
        rms, rms_mm = np.sqrt(sq / cnt), np.sqrt(sq_mm / cnt)
    return CheckResult(rms, rms_mm, nfr, 1000 * float(np.sqrt(shape_sq / shape_n)),
                       100 * (float(np.nanmean(scales)) - 1), len(frames))


def _check_inputs(rig: Rig, views: list[dict[int, Detection]]) -> None:
    if len(views) != len(rig):
        raise CalibrationError(f"check: {len(views)} sources for a calibration of "
                               f"{len(rig)} cameras ({', '.join(rig.names)})")
    for cam, v in zip(rig.cameras, views, strict=True):
        sizes = {d.image_size for d in v.values()}
        if sizes and sizes != {cam.size}:
            raise CalibrationError(f"check: {cam.name} images are {sizes.pop()}, the "
                                   f"calibration is for {cam.size[0]}x{cam.size[1]}")


def _square_scale(board: Board, X: FloatArray, ok: npt.NDArray[np.bool_]) -> float:
    """Mean measured / true distance between horizontally adjacent corners."""
    cols, rows = board.corner_grid
    grid = np.where(ok[:, None], X, np.nan).reshape(rows, cols, 3)
    d = np.linalg.norm(np.diff(grid, axis=1), axis=-1)
    return float(np.nanmean(d) / board.square_m) if np.isfinite(d).any() else np.nan


def _check_single(rig: Rig, board: Board, view: dict[int, Detection]) -> CheckResult:
    cam = rig.cameras[0]
    obj = board.object_points()
    sq, n, mm_sq = 0.0, 0, 0.0
    for d in view.values():
        ok, rv, tv = cv2.solvePnP(obj[d.ids], d.corners_px, cam.matrix, cam.distortions,
                                  flags=cv2.SOLVEPNP_IPPE)
        if not ok:
            continue
        proj, _ = cv2.projectPoints(obj[d.ids], rv, tv, cam.matrix, cam.distortions)
        e2 = np.sum((proj.reshape(-1, 2) - d.corners_px) ** 2, axis=1)
        depth = (obj[d.ids] @ Rotation.from_rotvec(rv.ravel()).as_matrix().T + tv.ravel())[:, 2]
        f = cam.matrix[[0, 1], [0, 1]].mean()
        sq += float(e2.sum())
        mm_sq += float((e2 * (depth / f * 1000) ** 2).sum())
        n += d.n
    if n == 0:
        raise CalibrationError(f"check: the board was not seen by {cam.name}")
    mm = float(np.sqrt(mm_sq / n))
    return CheckResult(np.array([np.sqrt(sq / n)]), np.array([mm]), np.array([len(view)]),
                       mm, np.nan, len(view))
