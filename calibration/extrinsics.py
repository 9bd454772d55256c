"""Extrinsic calibration: where each camera is, from synchronised views of one board.

Two cameras: OpenCV's ``stereoCalibrate`` with the intrinsics fixed. More: every camera's
board pose by PnP, relative poses averaged over shared frames, a spanning tree from camera 0
for a first guess, then a joint refinement of all camera and board poses (bundle adjustment,
intrinsics fixed, Huber loss; Levenberg-Marquardt on the normal equations,
`iaso.least_squares`; scipy's ``least_squares`` needed 100+ evaluations here, its sparse
solver converging slowly and its dense one paying an SVD per step) so that every camera lands
in one frame: camera 0's. Residuals are measured on undistorted normalised coordinates scaled
by the focal length (pixels, near enough), which makes the model pure numpy; the reported
RMS is recomputed in raw pixels through the full distortion model.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import cv2
import numpy as np
import numpy.typing as npt
from scipy.sparse import csr_matrix
from scipy.spatial.transform import Rotation

from calibration.boards import Board
from calibration.detection import Detection
from calibration.poses import angle_deg, average_rotation, compose, invert
from iaso.errors import CalibrationError
from iaso.least_squares import levenberg_marquardt
from iaso.rig import Camera, Rig

log = logging.getLogger(__name__)

FloatArray = npt.NDArray[np.float64]
MIN_SHARED_FRAMES = 3
MIN_CORNERS = 6
MAX_SPREAD_DEG = 5.0  # median disagreement of per-frame relative rotations


@dataclass
class ExtrinsicsResult:
    """Cameras in one frame (camera 0's) and how well the board reprojects.

    Attributes
    ----------
    rig : Rig
    rms_px : ndarray of shape (C,)
        Reprojection RMS per camera over the frames used.
    n_frames : ndarray of shape (C,)
        Frames used per camera.
    board_poses : dict of frame -> (R (3, 3), t (3,))
        Board to world (camera 0) for every frame used.
    method : str
    """

    rig: Rig
    rms_px: FloatArray
    n_frames: npt.NDArray[np.int64]
    board_poses: dict[int, tuple[FloatArray, FloatArray]] = field(repr=False)
    method: str = "bundle"


Views = list[dict[int, Detection]]  # per camera: frame index -> detection


def check_synchronised(names: list[str], frame_counts: list[int]) -> None:
    """Sources must hold the same number of frames to be paired frame by frame."""
    if len(set(frame_counts)) > 1:
        counts = ", ".join(f"{n} has {k}" for n, k in zip(names, frame_counts, strict=True))
        raise CalibrationError(f"views not synchronised: {counts} frames; extrinsics pair "
                               f"frame i of every camera, so all sources need the same frames")


def _pnp(board: Board, det: Detection, cam: Camera) -> tuple[FloatArray, FloatArray, float]:
    obj = board.object_points()[det.ids]
    ok, rv, tv = cv2.solvePnP(obj, det.corners_px, cam.matrix, cam.distortions,
                              flags=cv2.SOLVEPNP_IPPE)
    if not ok:
        raise CalibrationError(f"{cam.name}: board pose not found in {det.name}")
    rv, tv = cv2.solvePnPRefineLM(obj, det.corners_px, cam.matrix, cam.distortions, rv, tv)
    proj, _ = cv2.projectPoints(obj, rv, tv, cam.matrix, cam.distortions)
    err = float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - det.corners_px) ** 2, axis=1))))
    return Rotation.from_rotvec(rv.ravel()).as_matrix(), tv.ravel(), err


def calibrate_extrinsics(board: Board, views: Views, cameras: list[Camera], *,
                         method: str = "auto") -> ExtrinsicsResult:
    """Place ``cameras`` (intrinsics known) from synchronised board views.

    Parameters
    ----------
    views : list of dict frame -> Detection, one per camera (same frame numbering).
    method : "auto", "stereo" or "bundle"; auto is stereo for two cameras.
    """
    if len(views) != len(cameras) or len(cameras) < 2:
        raise CalibrationError(f"extrinsics need 2 or more cameras with detections, got "
                               f"{len(cameras)} cameras and {len(views)} sources")
    for cam, v in zip(cameras, views, strict=True):
        sizes = {d.image_size for d in v.values()}
        if sizes and sizes != {cam.size}:
            raise CalibrationError(f"{cam.name}: images are {sizes.pop()} but its intrinsics "
                                   f"were calibrated at {cam.size[0]}x{cam.size[1]}")
    views = [{f: d for f, d in v.items() if d.n >= MIN_CORNERS} for v in views]
    shared = [f for f in sorted(set().union(*views)) if sum(f in v for v in views) >= 2]
    if len(shared) < MIN_SHARED_FRAMES:
        raise CalibrationError(
            f"only {len(shared)} frames show the board to two cameras at once (need "
            f"{MIN_SHARED_FRAMES}): are the views synchronised, and does the board face "
            f"several cameras together?")
    if method == "auto":
        method = "stereo" if len(cameras) == 2 else "bundle"
    if method == "stereo":
        if len(cameras) != 2:
            raise CalibrationError(f"stereo needs exactly 2 cameras, got {len(cameras)}")
        return _stereo(board, views, cameras)
    return _bundle(board, views, cameras)


def _common(a: Detection, b: Detection):
    ids, ia, ib = np.intersect1d(a.ids, b.ids, return_indices=True)
    return ids, a.corners_px[ia], b.corners_px[ib]


def _stereo(board: Board, views: Views, cams: list[Camera]) -> ExtrinsicsResult:
    frames = [f for f in sorted(views[0]) if f in views[1]]
    pairs = [(f, *_common(views[0][f], views[1][f])) for f in frames]
    pairs = [p for p in pairs if p[1].size >= MIN_CORNERS]
    if len(pairs) < MIN_SHARED_FRAMES:
        raise CalibrationError(f"only {len(pairs)} synchronised frames show {MIN_CORNERS}+ "
                               f"common corners to both cameras (need {MIN_SHARED_FRAMES})")
    for _ in range(2):
        obj = [board.object_points()[p[1]].astype(np.float32) for p in pairs]
        ip0 = [p[2].astype(np.float32) for p in pairs]
        ip1 = [p[3].astype(np.float32) for p in pairs]
        c0, c1 = cams
        out = cv2.stereoCalibrateExtended(
            obj, ip0, ip1, c0.matrix, c0.distortions, c1.matrix, c1.distortions, c0.size,
            np.eye(3), np.zeros((3, 1)), flags=cv2.CALIB_FIX_INTRINSIC)
        R, T, rvecs, tvecs, per_view = out[5], out[6], out[9], out[10], out[11]
        limit = max(2.5 * float(np.median(per_view)), 0.5)
        bad = (per_view > limit).any(axis=1)
        if not bad.any() or len(pairs) - bad.sum() < MIN_SHARED_FRAMES:
            break
        log.info("stereo: dropped %d outlier frames (over %.2f px)", int(bad.sum()), limit)
        pairs = [p for p, b in zip(pairs, bad, strict=True) if not b]
    n = np.array([p[1].size for p in pairs], float)
    rms = np.sqrt((per_view**2 * n[:, None]).sum(axis=0) / n.sum())
    placed = [Camera(c0.name, c0.size, c0.matrix, c0.distortions),
              Camera(c1.name, c1.size, c1.matrix, c1.distortions,
                     Rotation.from_matrix(R).as_rotvec(), T.ravel())]
    poses = {p[0]: (Rotation.from_rotvec(rv.ravel()).as_matrix(), tv.ravel())
             for p, rv, tv in zip(pairs, rvecs, tvecs, strict=True)}
    rig = Rig(placed, world_frame=f"camera {c0.name}", up_axis="-y",
              metadata={"method": "stereo"})
    return ExtrinsicsResult(rig, rms, np.array([len(pairs)] * 2), poses, "stereo")


def _initial_poses(board: Board, views: Views, cams: list[Camera]):
    """PnP per view, relative poses per camera pair, a spanning tree from camera 0."""
    pnp = [{f: _pnp(board, d, cam) for f, d in v.items()} for v, cam in zip(views, cams,
                                                                              strict=True)]
    C = len(cams)
    rel: dict[tuple[int, int], tuple[FloatArray, FloatArray, int]] = {}
    for i in range(C):
        for j in range(C):
            common = sorted(set(pnp[i]) & set(pnp[j]))
            if i == j or len(common) < MIN_SHARED_FRAMES:
                continue
            Rs, ts = [], []
            for f in common:  # camera i -> camera j through the board of frame f
                Rbi, tbi = invert(*pnp[i][f][:2])
                Rji, tji = compose(*pnp[j][f][:2], Rbi, tbi)
                Rs.append(Rji)
                ts.append(tji)
            R_mean = average_rotation(np.array(Rs))
            spread = float(np.median([angle_deg(R, R_mean) for R in Rs]))
            if spread > MAX_SPREAD_DEG and i < j:
                log.warning("%s-%s: their relative pose varies by %.0f deg between frames: "
                            "views not synchronised, or a symmetric board seen half-turned",
                            cams[i].name, cams[j].name, spread)
            rel[(i, j)] = (R_mean, np.median(ts, axis=0), len(common))
    world = {0: (np.eye(3), np.zeros(3))}
    while len(world) < C:  # Prim: attach the camera sharing most frames with a placed one
        edges = [(rel[(i, j)][2], i, j) for (i, j) in rel if i in world and j not in world]
        if not edges:
            lost = [cams[k].name for k in range(C) if k not in world]
            raise CalibrationError(
                f"{', '.join(lost)} never {'sees' if len(lost) == 1 else 'see'} the board "
                f"in {MIN_SHARED_FRAMES}+ frames "
                f"together with an already placed camera: cannot join them to the rig")
        _, i, j = max(edges)
        Rji, tji = rel[(i, j)][:2]
        world[j] = compose(Rji, tji, *world[i])
    return pnp, [world[k] for k in range(C)]


def _observations(board: Board, views: Views, cams: list[Camera], frames: list[int]):
    """Flat arrays of every corner seen: camera, frame slot, object point, normalised xy."""
    slot = {f: k for k, f in enumerate(frames)}
    ci, fi, obj, xy = [], [], [], []
    for c, (v, cam) in enumerate(zip(views, cams, strict=True)):
        for f, d in v.items():
            if f not in slot:
                continue
            und = cv2.undistortPointsIter(d.corners_px.reshape(-1, 1, 2), cam.matrix,
                                          cam.distortions, None, None,
                                          (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS,
                                           30, 1e-10)).reshape(-1, 2)
            ci.append(np.full(d.n, c))
            fi.append(np.full(d.n, slot[f]))
            obj.append(board.object_points()[d.ids])
            xy.append(und)
    return (np.concatenate(ci), np.concatenate(fi), np.concatenate(obj), np.concatenate(xy))


def _residuals(x: FloatArray, C: int, ci, fi, obj, xy, focal) -> FloatArray:
    cam = np.vstack([np.zeros((1, 6)), x[:6 * (C - 1)].reshape(C - 1, 6)])
    brd = x[6 * (C - 1):].reshape(-1, 6)
    Rb, Rc = (Rotation.from_rotvec(v[:, :3]).as_matrix() for v in (brd, cam))
    X = np.einsum("nij,nj->ni", Rb[fi], obj) + brd[fi, 3:]
    Y = np.einsum("nij,nj->ni", Rc[ci], X) + cam[ci, 3:]
    proj = Y[:, :2] / Y[:, 2:3]
    return ((proj - xy) * focal[ci, None]).ravel()


def _jacobian(x: FloatArray, C: int, ci, fi, obj, xy, focal):
    """Sparse forward differences, shape (2M, P). Columns are grouped: a board's parameters
    touch only its own residuals, so one step moves every board at once (6 (C - 1) + 6
    evaluations); a camera's touch only its own observations."""
    n_cam = 6 * (C - 1)
    F = (x.size - n_cam) // 6
    base = _residuals(x, C, ci, fi, obj, xy, focal)
    rows2 = np.stack([2 * np.arange(ci.size), 2 * np.arange(ci.size) + 1], axis=1)
    R, Cc, V = [], [], []
    for k in range(n_cam + 6):
        cols = [k] if k < n_cam else list(n_cam + 6 * np.arange(F) + (k - n_cam))
        h = 1e-6 * np.maximum(np.abs(x[cols]), 1e-2)
        step = x.copy()
        step[cols] += h
        diff = (_residuals(step, C, ci, fi, obj, xy, focal) - base).reshape(-1, 2)
        if k < n_cam:
            m = ci == k // 6 + 1
            R.append(rows2[m].ravel())
            Cc.append(np.full(2 * m.sum(), k))
            V.append((diff[m] / h[0]).ravel())
        else:
            R.append(rows2.ravel())
            Cc.append(np.repeat(n_cam + 6 * fi + (k - n_cam), 2))
            V.append((diff / h[fi, None]).ravel())
    return csr_matrix((np.concatenate(V), (np.concatenate(R), np.concatenate(Cc))),
                      shape=(base.size, x.size))


def _huber_cost(r: FloatArray, k: float) -> float:
    e = np.linalg.norm(r.reshape(-1, 2), axis=1)
    return float(np.where(e <= k, 0.5 * e**2, k * (e - 0.5 * k)).sum())


@dataclass
class _Linearised:
    """Residuals at a point and, once a step is proposed from it, the Huber-reweighted
    normal equations (kept: a rejected step proposes again from the same point)."""

    r: FloatArray
    normal: tuple[FloatArray, FloatArray] | None = None


def _minimise(x: FloatArray, args: tuple, *, huber_px: float = 1.0,
              max_iter: int = 100) -> tuple[FloatArray, FloatArray]:
    """Minimise the Huber cost of `_residuals` (per 2-D residual) from ``x``.

    Damped Gauss-Newton (`iaso.least_squares`) on the dense normal equations (a few hundred
    parameters) with iteratively reweighted residuals for the Huber loss (Triggs et al.,
    Bundle adjustment: a modern synthesis, 2000, section 6). Returns (x, residuals).
    """
    def evaluate(x):
        r = _residuals(x, *args)
        return _huber_cost(r, huber_px), _Linearised(r)

    def propose(x, at: _Linearised, lam):
        if at.normal is None:
            J = _jacobian(x, *args)
            e = np.linalg.norm(at.r.reshape(-1, 2), axis=1)
            w = np.repeat(np.where(e <= huber_px, 1.0, huber_px / np.maximum(e, 1e-12)), 2)
            at.normal = ((J.T @ J.multiply(w[:, None]).tocsr()).toarray(), J.T @ (w * at.r))
        H, g = at.normal
        return x + np.linalg.solve(H + lam * np.diag(np.diag(H) + 1e-12), -g)

    got = levenberg_marquardt(evaluate, propose, x, max_iter=max_iter, rtol=1e-10,
                              lam_up=10.0, lam_down=10.0)
    return got.x, got.state.r


def _bundle(board: Board, views: Views, cams: list[Camera]) -> ExtrinsicsResult:
    pnp, cam_poses = _initial_poses(board, views, cams)
    C = len(cams)
    frames = [f for f in sorted(set().union(*views)) if sum(f in v for v in views) >= 2]
    boards0 = []
    for f in frames:  # board -> world through the camera that sees it best
        c = min((k for k in range(C) if f in pnp[k]), key=lambda k: pnp[k][f][2])
        boards0.append(compose(*invert(*cam_poses[c]), *pnp[c][f][:2]))
    focal = np.array([c.matrix[[0, 1], [0, 1]].mean() for c in cams])
    x0 = np.concatenate([np.r_[Rotation.from_matrix(R).as_rotvec(), t]
                         for R, t in [*cam_poses[1:], *boards0]])
    obs = _observations(board, views, cams, frames)
    for rnd in range(2):  # refine, drop (camera, frame) outliers once, refine again
        ci, fi = obs[0], obs[1]
        x0, fun = _minimise(x0, (C, *obs, focal))
        if rnd == 1:
            break
        res = fun.reshape(-1, 2)
        key = ci * len(frames) + fi
        sq = np.bincount(key, (res**2).sum(axis=1), C * len(frames))
        cnt = np.bincount(key, None, C * len(frames))
        view_rms = np.sqrt(sq[cnt > 0] / cnt[cnt > 0])
        limit = max(3 * float(np.median(view_rms)), 1.0)
        bad = np.flatnonzero(cnt > 0)[view_rms > limit]
        if bad.size == 0:
            break
        log.info("bundle: dropped %d camera views over %.2f px", bad.size, limit)
        for k in bad:
            views[k // len(frames)].pop(frames[k % len(frames)], None)
        keep = ~np.isin(key, bad)
        obs = tuple(a[keep] for a in obs)
    x = x0
    cam = np.vstack([np.zeros((1, 6)), x[:6 * (C - 1)].reshape(C - 1, 6)])
    brd = x[6 * (C - 1):].reshape(-1, 6)
    placed = [Camera(c.name, c.size, c.matrix, c.distortions, cam[k, :3], cam[k, 3:])
              for k, c in enumerate(cams)]
    Rb = Rotation.from_rotvec(brd[:, :3]).as_matrix()
    poses = {f: (Rb[k], brd[k, 3:]) for k, f in enumerate(frames)}
    rms, counts = reprojection_rms(board, views, placed, poses)
    rig = Rig(placed, world_frame=f"camera {cams[0].name}", up_axis="-y",
              metadata={"method": "bundle adjustment"})
    return ExtrinsicsResult(rig, rms, counts, poses, "bundle")


def reprojection_rms(board: Board, views: Views, cameras: list[Camera],
                     poses: dict[int, tuple[FloatArray, FloatArray]]):
    """Per-camera RMS (px, full distortion model) of the board at ``poses``.

    Returns (rms_px (C,), n_frames (C,)).
    """
    rms, counts = [], []
    for v, cam in zip(views, cameras, strict=True):
        sq, n, k = 0.0, 0, 0
        for f, d in v.items():
            if f not in poses:
                continue
            Rb, tb = poses[f]
            X = board.object_points()[d.ids] @ Rb.T + tb
            err = cam.project(X) - d.corners_px
            sq += float((err**2).sum())
            n += d.n
            k += 1
        rms.append(np.sqrt(sq / n) if n else np.nan)
        counts.append(k)
    return np.array(rms), np.array(counts)
