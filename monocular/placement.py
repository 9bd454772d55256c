"""The body placed in the camera's frame, each instant: a perspective-n-point fit of
MediaPipe's metric world landmarks to its 2D landmarks.

MediaPipe's world landmarks are a metric skeleton (origin between the hips, axes roughly the
camera's) without position; the 2D landmarks are where it is seen. The rotation ``R`` and
translation ``t`` with ``x_cam = R x_world + t`` that reproject the world landmarks onto the
2D ones give the body's distance and position from its size (Lepetit et al. 2009 frame the
problem; here it is solved directly):

1. ``R = I``, ``t`` from the linear equations of the normalised image coordinates
   (``x + t_x = u (z + t_z)``, the same for ``v``), weighted least squares per frame;
2. a few Gauss-Newton steps on the reprojection error of all six parameters (rotation as a
   left perturbation ``exp([w]x) R``), batched over frames (one 6x6 solve each),
   reweighted (Huber's weights for the first half of the steps, Cauchy's after) so one
   misplaced landmark does not drag the body.

The depth is only as right as the skeleton's size: MediaPipe's body is an average-sized one,
so a tall person is placed too close (about 8 % on the pose2sim demo).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.spatial.transform import Rotation

from iaso.skeleton import Landmark

FloatArray = npt.NDArray[np.float64]

_L = Landmark
#: Landmarks the placement fits: the trunk and limbs (the face is small and the hands are
#: the least certain of MediaPipe's landmarks).
PLACEMENT_LANDMARKS: tuple[Landmark, ...] = (
    _L.NOSE, _L.LEFT_EAR, _L.RIGHT_EAR, _L.LEFT_SHOULDER, _L.RIGHT_SHOULDER, _L.LEFT_ELBOW,
    _L.RIGHT_ELBOW, _L.LEFT_WRIST, _L.RIGHT_WRIST, _L.LEFT_HIP, _L.RIGHT_HIP, _L.LEFT_KNEE,
    _L.RIGHT_KNEE, _L.LEFT_ANKLE, _L.RIGHT_ANKLE, _L.LEFT_HEEL, _L.RIGHT_HEEL,
    _L.LEFT_FOOT_INDEX, _L.RIGHT_FOOT_INDEX)
#: A frame needs the four trunk corners and this many fitted landmarks in all.
MIN_POINTS = 6
TRUNK = (_L.LEFT_SHOULDER, _L.RIGHT_SHOULDER, _L.LEFT_HIP, _L.RIGHT_HIP)


@dataclass(frozen=True)
class Placement:
    """Per-frame pose of the world landmarks in the camera frame, ``x_cam = R x + t``.

    rotation : ndarray of shape (F, 3, 3); translation : ndarray of shape (F, 3), metres.
    rms_px : ndarray of shape (F,), weighted RMS reprojection error of the fitted landmarks.
    placed : ndarray of shape (F,), bool: frames with enough landmarks (NaN elsewhere).
    """

    rotation: FloatArray
    translation: FloatArray
    rms_px: FloatArray
    placed: npt.NDArray[np.bool_]

    def apply(self, world: FloatArray) -> FloatArray:
        """world : ndarray of shape (F, N, 3) -> camera-frame points, same shape."""
        return (np.einsum("fij,fnj->fni", self.rotation, np.asarray(world, dtype=np.float64))
                + self.translation[:, None, :])


def _linear_translation(W: FloatArray, xn: FloatArray, yn: FloatArray, w: FloatArray
                        ) -> FloatArray:
    """Step 1: t (F, 3) with R = I, from (F, N) normalised coordinates and weights."""
    A = np.zeros((W.shape[0], 3, 3))
    b = np.zeros((W.shape[0], 3))
    for axis, s in ((0, xn), (1, yn)):
        row = np.zeros((*s.shape, 3))
        row[..., axis] = 1.0
        row[..., 2] = -s
        rhs = s * W[..., 2] - W[..., axis]
        A += np.einsum("fn,fni,fnj->fij", w, row, row)
        b += np.einsum("fn,fni,fn->fi", w, row, rhs)
    return np.linalg.solve(A + 1e-12 * np.eye(3), b)


def _skew(v: FloatArray) -> FloatArray:
    """[v]x of vectors (..., 3) -> (..., 3, 3)."""
    out = np.zeros((*v.shape, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def place_body(world: npt.ArrayLike, pixels: npt.ArrayLike, weights: npt.ArrayLike,
               matrix: npt.ArrayLike, *, iterations: int = 8, huber_px: float = 10.0,
               landmarks: tuple[Landmark, ...] = PLACEMENT_LANDMARKS,
               start: Placement | None = None) -> Placement:
    """Place each frame's world landmarks where the camera sees them (module docstring).

    Parameters
    ----------
    world : array of shape (F, 33, 3)
        MediaPipe world landmarks (metres), NaN where no person.
    pixels : array of shape (F, 33, 2)
        The same landmarks' undistorted pixel coordinates.
    weights : array of shape (F, 33)
        Visibility (0 drops a landmark).
    matrix : array of shape (3, 3)
        Intrinsic matrix of the undistorted pixels.
    iterations : int
        Gauss-Newton steps after the linear start.
    huber_px : float
        Scale (pixels) of the robust weights: residuals beyond it count less.
    landmarks : sequence of Landmark
        The landmarks fitted.
    start : Placement, optional
        Where to start instead of step 1 (live: the previous instant), per frame where it
        is placed; a few steps then suffice.

    Returns
    -------
    Placement
        NaN pose (and ``placed`` False) in frames without the four trunk corners or with
        fewer than `MIN_POINTS` landmarks.
    """
    idx = [int(j) for j in landmarks]
    W = np.asarray(world, dtype=np.float64)[:, idx]
    px = np.asarray(pixels, dtype=np.float64)[:, idx]
    vis = np.nan_to_num(np.asarray(weights, dtype=np.float64)[:, idx])
    K = np.asarray(matrix, dtype=np.float64)
    F = W.shape[0]
    ok = np.isfinite(W).all(-1) & np.isfinite(px).all(-1) & (vis > 0)
    trunk = [idx.index(int(j)) for j in TRUNK]
    placed = (ok.sum(axis=1) >= MIN_POINTS) & ok[:, trunk].all(axis=1)
    w = np.where(ok & placed[:, None], vis, 0.0)
    W = np.where(ok[..., None], W, 0.0)
    fx, fy = K[0, 0], K[1, 1]
    xn = np.where(ok, (px[..., 0] - K[0, 2]) / fx, 0.0)
    yn = np.where(ok, (px[..., 1] - K[1, 2]) / fy, 0.0)
    wp = np.where(placed, 1.0, 0.0)[:, None] * np.ones_like(w)  # keeps empty frames solvable
    t = _linear_translation(W, xn, yn, w + 1e-9 * wp)
    R = np.tile(np.eye(3), (F, 1, 1))
    if start is not None:
        warm = start.placed
        R[warm], t[warm] = start.rotation[warm], start.translation[warm]
    huber = huber_px / fx
    for it in range(iterations):
        X = np.einsum("fij,fnj->fni", R, W) + t[:, None]
        z = np.where(np.abs(X[..., 2]) > 1e-6, X[..., 2], 1e-6)
        r = np.stack([X[..., 0] / z - xn, X[..., 1] / z - yn], axis=-1)  # (F, N, 2)
        dproj = np.zeros((F, W.shape[1], 2, 3))
        dproj[..., 0, 0] = dproj[..., 1, 1] = 1.0 / z
        dproj[..., 0, 2] = -X[..., 0] / z ** 2
        dproj[..., 1, 2] = -X[..., 1] / z ** 2
        # x = exp([w]x) R W + t: dx/dw = -[R W]x, dx/dt = I
        J = np.concatenate([-dproj @ _skew(X - t[:, None]), dproj], axis=-1)  # (F, N, 2, 6)
        norm = np.linalg.norm(r, axis=-1)
        if it < iterations // 2:  # Huber while far from the answer, then Cauchy
            wh = w * np.where(norm > huber, huber / np.maximum(norm, 1e-12), 1.0)
        else:
            wh = w / (1.0 + (norm / huber) ** 2)
        H = np.einsum("fn,fnki,fnkj->fij", wh, J, J) + 1e-9 * np.eye(6)
        g = np.einsum("fn,fnki,fnk->fi", wh, J, r)
        step = -np.linalg.solve(H, g[..., None])[..., 0]
        R = Rotation.from_rotvec(step[:, :3]).as_matrix() @ R
        t = t + step[:, 3:]
    X = np.einsum("fij,fnj->fni", R, W) + t[:, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        uv = X[..., :2] / X[..., 2:3] * np.array([fx, fy]) + K[:2, 2]
        err2 = np.sum((uv - px) ** 2, axis=-1)
        rms = np.sqrt(np.sum(np.where(w > 0, w * err2, 0.0), axis=1) / np.sum(w, axis=1))
    R[~placed] = np.nan
    t[~placed] = np.nan
    rms[~placed] = np.nan
    return Placement(R, t, rms, placed)
