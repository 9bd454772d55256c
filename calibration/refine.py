"""Refine a calibrated rig on a take's own MediaPipe landmarks (Anipose's idea).

A rig calibrated elsewhere (a Qualisys file, a board session) can sit a few pixels off the
way the pose detector sees the body: a camera nudged since, a principal point off, or a
detector bias that depends on the viewing angle. With three or more cameras the error shows
as steady per-camera residuals (`triangulation.view_offsets`); with two it is partly
invisible (along the epipolar lines) and moves the points in depth. This module adjusts every
camera's extrinsics (and optionally its principal point) together with the take's 3D
landmarks, by robust bundle adjustment:

1. The take is triangulated robustly with the given rig (`triangulation.robust`, swaps
   corrected, outlier views dropped); only landmarks kept from at least ``min_views`` views
   whose visibility is at least ``min_visibility`` are observations.
2. Levenberg-Marquardt on the soft-L1 cost of the 2D reprojection residuals (raw pixels,
   full OpenCV camera model, analytic Jacobians from ``cv2.projectPoints``), the points
   eliminated by a Schur complement (Triggs et al., Bundle adjustment: a modern synthesis,
   2000, section 6.1), so each step solves one small camera system.
3. Priors fix the gauge and keep the rig physical: every camera's centre is held near its
   calibrated position (``position_prior_m`` per pixel), which fixes the similarity of the
   whole scene (the refined centres are the least-squares fit of the originals), so the
   world frame, its up axis and its metres stay those of the input rig; every camera's
   rotation is held softly (``rotation_prior_deg`` per pixel), which pins the near-gauge of
   a common shift of the scene (each camera turning after it) and the rolls a short take
   cannot determine; free principal points are held the same way
   (``principal_point_prior_px``). The defaults trust a lab calibration's camera positions
   (half a millimetre weighs like a pixel) and let orientations move by tenths of a degree:
   refined on either half of the pose2sim demo and measured on the other, that generalised
   better than free positions or free principal points.
4. The selection is repeated with the refined rig (``rounds``): views rejected for a
   calibration error come back.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import cv2
import numpy as np
import numpy.typing as npt
from scipy.spatial.transform import Rotation

from iaso.errors import CalibrationError, UsageError, require_positive, require_unit
from iaso.least_squares import levenberg_marquardt
from iaso.rig import Camera, Rig
from iaso.skeleton import N_LANDMARKS, Landmark
from triangulation.landmarks import check_keypoints
from triangulation.robust import RobustSettings, triangulate_robust

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

#: Landmarks used by default: shoulders to feet (the face is seen from the front only, and
#: MediaPipe draws one on the back of the head).
BODY: tuple[Landmark, ...] = tuple(lm for lm in Landmark if lm >= Landmark.LEFT_SHOULDER)


@dataclass(frozen=True)
class RigRefineSettings:
    """Typed settings of `refine_rig`.

    min_visibility : views below this MediaPipe visibility are not observations.
    min_views : landmarks kept from fewer views (by the robust triangulation) are left out.
    landmarks : landmarks used.
    loss_scale_px : scale of the soft-L1 loss (residuals beyond it count less and less).
    principal_point : refine each camera's principal point too.
    position_prior_m : camera centre movement weighted like one pixel of residual.
    rotation_prior_deg : camera rotation weighted like one pixel.
    principal_point_prior_px : principal point movement weighted like one pixel.
    max_reprojection_px : outlier view threshold of the robust triangulation.
    rounds : select views and adjust, this many times.
    max_iter : Levenberg-Marquardt iterations per round.
    min_frames : fewest frames with observations.
    min_camera_views : fewest observations per camera.
    """

    min_visibility: float = 0.8
    min_views: int = 3
    landmarks: tuple[Landmark, ...] = BODY
    loss_scale_px: float = 3.0
    principal_point: bool = False
    position_prior_m: float = 0.0005
    rotation_prior_deg: float = 0.05
    principal_point_prior_px: float = 20.0
    max_reprojection_px: float = 10.0
    rounds: int = 2
    max_iter: int = 50
    min_frames: int = 10
    min_camera_views: int = 100

    def __post_init__(self) -> None:
        require_unit(self, ("min_visibility",))
        if self.min_views < 3:
            raise UsageError(f"min_views must be >= 3 (two views cannot see an error along "
                             f"their epipolar lines), got {self.min_views}")
        require_positive(self, ("loss_scale_px", "position_prior_m", "rotation_prior_deg",
                                "principal_point_prior_px", "max_reprojection_px"))
        for name in ("rounds", "max_iter", "min_frames", "min_camera_views"):
            if getattr(self, name) < 1:
                raise UsageError(f"{name} must be >= 1, got {getattr(self, name)}")
        if not self.landmarks:
            raise UsageError("landmarks must name at least one landmark")


@dataclass(frozen=True)
class RigRefinement:
    """What `refine_rig` returns.

    rig : Rig
        The refined rig (same names, sizes, focal lengths, distortions, world frame).
    before_px, after_px : ndarray of shape (C, 2)
        Median and p90 reprojection error (pixels) of each camera's observations: before,
        the first selection at its robust points with the input rig; after, the last
        selection at the adjusted points with the refined rig.
    n_views : ndarray of shape (C,), int
        Observations per camera (last round).
    n_frames : int
        Frames with observations (last round).
    rotation_change_deg, position_change_m : ndarray of shape (C,)
        How far each camera turned and moved.
    principal_point_change_px : ndarray of shape (C, 2)
    iterations : int
        Levenberg-Marquardt iterations, all rounds.
    """

    rig: Rig
    before_px: FloatArray
    after_px: FloatArray
    n_views: IntArray
    n_frames: int
    rotation_change_deg: FloatArray
    position_change_m: FloatArray
    principal_point_change_px: FloatArray
    iterations: int = 0

    def report(self) -> list[str]:
        """One line per camera: observations, reprojection before/after, how it moved."""
        lines = []
        for k, name in enumerate(self.rig.names):
            b, a, pp = self.before_px[k], self.after_px[k], self.principal_point_change_px[k]
            lines.append(
                f"{name}: {self.n_views[k]} views; reprojection median {b[0]:.1f} -> "
                f"{a[0]:.1f} px, p90 {b[1]:.1f} -> {a[1]:.1f} px; turned "
                f"{self.rotation_change_deg[k]:.2f} deg, moved "
                f"{1000 * self.position_change_m[k]:.0f} mm, principal point "
                f"{pp[0]:+.1f} {pp[1]:+.1f} px")
        return lines


@dataclass(frozen=True)
class _Observations:
    """Flat observations: camera (M,), point (M,), pixels (M, 2); points (N, 3) to start."""

    cam: IntArray
    point: IntArray
    xy: FloatArray
    points: FloatArray
    n_frames: int


def _select(rig: Rig, kp: FloatArray, s: RigRefineSettings) -> _Observations:
    """Observations: views the robust triangulation kept for well-seen landmarks."""
    rs = RobustSettings(max_reprojection_px=s.max_reprojection_px, fill_single_view=False)
    tri = triangulate_robust(rig, kp, None, rs)
    kp = tri.unswapped(kp)
    cols = np.zeros(N_LANDMARKS, dtype=bool)
    cols[[int(lm) for lm in s.landmarks]] = True
    obs = tri.used & (np.nan_to_num(kp[..., 2]) >= s.min_visibility) & cols[None, None]
    good = (obs.sum(axis=0) >= s.min_views) & np.isfinite(tri.points).all(-1)  # (F, L)
    obs &= good[None]
    index = np.full(good.shape, -1)
    index[good] = np.arange(int(good.sum()))
    c, f, j = np.nonzero(obs)
    return _Observations(c.astype(np.int64), index[f, j].astype(np.int64), kp[c, f, j, :2],
                         tri.points[good], int(good.any(axis=1).sum()))


def _check(rig: Rig, kp: FloatArray, obs: _Observations, s: RigRefineSettings) -> None:
    if obs.n_frames < s.min_frames:
        raise CalibrationError(
            f"only {obs.n_frames} frames have body landmarks seen by {s.min_views}+ cameras "
            f"with visibility >= {s.min_visibility:g} (of {kp.shape[1]} frames); need "
            f"{s.min_frames}: use a longer take where the whole body is in view")
    counts = np.bincount(obs.cam, minlength=len(rig))
    few = [f"{n} {k}" for n, k in zip(rig.names, counts, strict=True)
           if k < s.min_camera_views]
    if few:
        raise CalibrationError(f"too few landmark views shared with {s.min_views - 1}+ other "
                               f"cameras: {', '.join(few)} (need {s.min_camera_views} each)")


def _params(cam: Camera) -> FloatArray:
    return np.concatenate([cam.rotation, cam.translation, cam.matrix[:2, 2]])


def _camera(cam: Camera, p: FloatArray) -> Camera:
    K = cam.matrix.copy()
    K[:2, 2] = p[6:8]
    return Camera(cam.name, cam.size, K, cam.distortions.copy(), p[:3].copy(), p[3:6].copy())


def _linearise(cams: list[Camera], params: FloatArray, X: FloatArray, obs: _Observations):
    """Residuals (M, 2) and Jacobians wrt camera (M, 2, 8) and point (M, 2, 3)."""
    M = obs.cam.size
    r, Jc, Jp = np.empty((M, 2)), np.empty((M, 2, 8)), np.empty((M, 2, 3))
    for c, cam in enumerate(cams):
        m = np.flatnonzero(obs.cam == c)
        if m.size == 0:
            continue
        p = params[c]
        K = cam.matrix.copy()
        K[:2, 2] = p[6:8]
        uv, J = cv2.projectPoints(X[obs.point[m]].reshape(-1, 1, 3), p[:3], p[3:6], K,
                                  cam.distortions)
        J = J.reshape(m.size, 2, -1)
        r[m] = uv.reshape(-1, 2) - obs.xy[m]
        Jc[m, :, :6] = J[..., :6]
        Jc[m, :, 6:] = J[..., 8:10]
        # d/dX = d/dt R (x_cam = R X + t)
        Jp[m] = J[..., 3:6] @ Rotation.from_rotvec(p[:3]).as_matrix()
    return r, Jc, Jp


def _prior_residual(p: FloatArray, p0: FloatArray, R0: FloatArray, c0: FloatArray,
                    s: RigRefineSettings) -> FloatArray:
    """One camera's prior residuals (8,): centre (3), rotation (3), principal point (2)."""
    turn = (Rotation.from_rotvec(p[:3]) * Rotation.from_matrix(R0).inv()).as_rotvec()
    R = Rotation.from_rotvec(p[:3]).as_matrix()
    return np.concatenate([(-R.T @ p[3:6] - c0) / s.position_prior_m,
                           np.degrees(turn) / s.rotation_prior_deg,
                           (p[6:8] - p0[6:8]) / s.principal_point_prior_px])


def _priors(params: FloatArray, start: FloatArray, s: RigRefineSettings):
    """Prior residuals (C, 8) and their Jacobians (C, 8, 8) (central differences: 8
    parameters a camera)."""
    C = params.shape[0]
    r, J = np.zeros((C, 8)), np.zeros((C, 8, 8))
    h = 1e-7
    for c in range(C):
        R0 = Rotation.from_rotvec(start[c, :3]).as_matrix()
        c0 = -R0.T @ start[c, 3:6]
        r[c] = _prior_residual(params[c], start[c], R0, c0, s)
        for k in range(8):
            d = np.zeros(8)
            d[k] = h
            J[c, :, k] = (_prior_residual(params[c] + d, start[c], R0, c0, s)
                          - _prior_residual(params[c] - d, start[c], R0, c0, s)) / (2 * h)
    return r, J


def _cost(r: FloatArray, prior: FloatArray, scale: float) -> float:
    sq = (r ** 2).sum(axis=1)
    return float(2 * scale ** 2 * (np.sqrt(1 + sq / scale ** 2) - 1).sum() + (prior ** 2).sum())


def _normal_equations(r, Jc, Jp, prior, Jpr, obs: _Observations, C: int, scale: float):
    """Soft-L1 reweighted normal-equation blocks: U (C, 8, 8), V (N, 3, 3), W (M, 8, 3),
    gradients gc (C, 8), gp (N, 3)."""
    w = 1.0 / np.sqrt(1.0 + (r ** 2).sum(axis=1) / scale ** 2)
    N = obs.points.shape[0]
    U = np.einsum("cki,ckj->cij", Jpr, Jpr)
    np.add.at(U, obs.cam, np.einsum("mki,m,mkj->mij", Jc, w, Jc))
    V = np.zeros((N, 3, 3))
    np.add.at(V, obs.point, np.einsum("mki,m,mkj->mij", Jp, w, Jp))
    W = np.einsum("mki,m,mkj->mij", Jc, w, Jp)
    gc = np.einsum("cki,ck->ci", Jpr, prior)
    np.add.at(gc, obs.cam, np.einsum("mki,m,mk->mi", Jc, w, r))
    gp = np.zeros((N, 3))
    np.add.at(gp, obs.point, np.einsum("mki,m,mk->mi", Jp, w, r))
    return U, V, W, gc, gp


def _damped_step(U, V, W, gc, gp, obs: _Observations, free: npt.NDArray[np.bool_],
                 lam: float) -> tuple[FloatArray, FloatArray]:
    """Camera (C, 8) and point (N, 3) steps: the points eliminated by the Schur complement."""
    C, N = U.shape[0], V.shape[0]
    Ud = U + lam * np.einsum("cii->ci", U)[:, :, None] * np.eye(8) + 1e-9 * np.eye(8)
    Vd = V + lam * np.einsum("nii->ni", V)[:, :, None] * np.eye(3) + 1e-9 * np.eye(3)
    Vinv = np.linalg.inv(Vd)
    Wd = np.zeros((C, N, 8, 3))
    Wd[obs.cam, obs.point] = W
    WV = np.einsum("cnpi,nij->cnpj", Wd, Vinv)
    S = np.zeros((C, 8, C, 8))
    S[np.arange(C), :, np.arange(C), :] = Ud
    S -= np.einsum("anpj,bnqj->apbq", WV, Wd)
    rhs = -gc + np.einsum("cnpj,nj->cp", WV, gp)
    keep = free.ravel()
    S2 = S.reshape(8 * C, 8 * C)[np.ix_(keep, keep)]
    dc = np.zeros(8 * C)
    dc[keep] = np.linalg.solve(S2, rhs.ravel()[keep])
    dc = dc.reshape(C, 8)
    dX = -np.einsum("nij,nj->ni", Vinv, gp + np.einsum("cnpi,cp->ni", Wd, dc))
    return dc, dX


def _adjust(cams: list[Camera], anchor: list[Camera], obs: _Observations,
            s: RigRefineSettings):
    """Levenberg-Marquardt from the cameras' parameters, the priors holding them near
    ``anchor`` (the input rig): (params (C, 8), points (N, 3), iterations)."""
    C = len(cams)
    start = np.stack([_params(c) for c in anchor])
    free = np.ones((C, 8), dtype=bool)
    free[:, 6:] = s.principal_point

    def evaluate(x):
        p, pts = x
        r, Jc, Jp = _linearise(cams, p, pts, obs)
        prior, Jpr = _priors(p, start, s)
        return (_cost(r, prior, s.loss_scale_px),
                _normal_equations(r, Jc, Jp, prior, Jpr, obs, C, s.loss_scale_px))

    def propose(x, blocks, lam):
        dc, dX = _damped_step(*blocks, obs, free, lam)
        return x[0] + dc, x[1] + dX

    got = levenberg_marquardt(evaluate, propose,
                              (np.stack([_params(c) for c in cams]), obs.points.copy()),
                              max_iter=s.max_iter, rtol=1e-7)
    return got.x[0], got.x[1], got.iterations


def _camera_errors(err: FloatArray, cam: IntArray, C: int) -> FloatArray:
    out = np.full((C, 2), np.nan)
    for c in range(C):
        e = err[cam == c]
        if e.size:
            out[c] = np.median(e), np.percentile(e, 90)
    return out


def refine_rig(rig: Rig, keypoints: FloatArray,
               settings: RigRefineSettings | None = None) -> RigRefinement:
    """Bundle-adjust a rig's extrinsics (and optionally principal points) on a take.

    Parameters
    ----------
    rig : Rig with C >= 3 cameras.
    keypoints : ndarray of shape (C, F, 33, 3)
        MediaPipe pixel x, pixel y, visibility per camera and frame, the cameras in rig
        order; NaN where a camera saw no person.
    settings : RigRefineSettings, optional

    Returns
    -------
    RigRefinement
        The refined rig and the reprojection errors before and after.

    Raises
    ------
    CalibrationError
        Fewer than 3 cameras, too few frames or too few views of a camera.
    """
    s = settings or RigRefineSettings()
    if len(rig) < 3:
        raise CalibrationError(f"refining a rig needs at least 3 cameras (with two, an error "
                               f"along their epipolar lines cannot be seen); got {len(rig)} "
                               f"({', '.join(rig.names)})")
    kp = check_keypoints(rig, keypoints, N_LANDMARKS)
    current, before, iterations = rig, None, 0
    for _ in range(s.rounds):
        obs = _select(current, kp, s)
        _check(rig, kp, obs, s)
        if before is None:  # the input rig at its own robust points, first selection
            before = _camera_errors(_errors(rig, obs, obs.points), obs.cam, len(rig))
        params, X, it = _adjust(current.cameras, rig.cameras, obs, s)
        iterations += it
        current = replace(current, cameras=[_camera(c, p) for c, p in
                                            zip(current.cameras, params, strict=True)],
                          metadata=dict(rig.metadata))
    after = _camera_errors(_errors(current, obs, X), obs.cam, len(rig))
    return _result(rig, current, before, after, obs, iterations)


def _errors(rig: Rig, obs: _Observations, X: FloatArray) -> FloatArray:
    """Reprojection error (M,) of every observation at points X (N, 3)."""
    err = np.empty(obs.cam.size)
    for c, cam in enumerate(rig.cameras):
        m = obs.cam == c
        err[m] = np.linalg.norm(cam.project(X[obs.point[m]]) - obs.xy[m], axis=-1)
    return err


def _result(rig: Rig, refined: Rig, before, after, obs: _Observations,
            iterations: int) -> RigRefinement:
    turn = np.array([np.degrees(Rotation.from_matrix(
        b.rotation_matrix @ a.rotation_matrix.T).magnitude()) for a, b in
        zip(rig.cameras, refined.cameras, strict=True)])
    moved = np.array([np.linalg.norm(b.position - a.position) for a, b in
                      zip(rig.cameras, refined.cameras, strict=True)])
    pp = np.array([b.matrix[:2, 2] - a.matrix[:2, 2] for a, b in
                   zip(rig.cameras, refined.cameras, strict=True)])
    refined.metadata["refined"] = (f"bundle adjustment on {obs.n_frames} frames of MediaPipe "
                                   f"landmarks ({obs.cam.size} views)")
    return RigRefinement(refined, before, after, np.bincount(obs.cam, minlength=len(rig)),
                         obs.n_frames, turn, moved, pp, iterations)
