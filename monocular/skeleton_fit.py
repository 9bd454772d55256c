"""A skeleton with per-take constant bone lengths fitted to one camera's 2D landmarks over
time (offline), instead of MediaPipe's regressed depth taken as it is.

One view fixes each joint's direction from the camera, not its distance. What fixes the
distances here, as robust non-linear least squares over windows of frames (soft-L1 loss,
sparse analytic Jacobian, `iaso.least_squares.minimise_soft_l1`), every term in metres at
the body's distance over its tolerance:

(a) the 2D landmarks: normalised image residuals times the body's distance, over
    ``image_m``, weighted by ``sqrt(visibility)``;
(b) bone lengths constant over the take (`take_bone_lengths`: each bone's longest
    projection, when it lay across the view, on both sides), ``bone_m``;
(c) MediaPipe's depth as a prior: each joint's depth relative to the pelvis as the placed
    world landmarks have it (`monocular.placement`), ``depth_m``;
(d) the pelvis at the distance the placement found (smoothed over the take): the overall
    scale, which nothing else in one view fixes, ``root_m``;
(e) smooth motion: second differences, ``accel_m_s2`` metres per second squared;
(f) feet on the floor where a foot rests (`monocular.floor`): the contact's height over
    the floor is the one that landmark has resting, ``contact_m``.

The fitted landmarks are `FIT_LANDMARKS`; the others (face, hands) move with the fitted
landmark they hang from (`FOLLOWS`). All in the camera frame.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.sparse import coo_matrix

from iaso.errors import UsageError, require_positive
from iaso.least_squares import minimise_soft_l1
from iaso.skeleton import Landmark, mirror
from triangulation.bones import LIMB_BONES

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

_L = Landmark
FIT_LANDMARKS: tuple[Landmark, ...] = (
    _L.NOSE, _L.LEFT_SHOULDER, _L.RIGHT_SHOULDER, _L.LEFT_ELBOW, _L.RIGHT_ELBOW,
    _L.LEFT_WRIST, _L.RIGHT_WRIST, _L.LEFT_HIP, _L.RIGHT_HIP, _L.LEFT_KNEE, _L.RIGHT_KNEE,
    _L.LEFT_ANKLE, _L.RIGHT_ANKLE, _L.LEFT_HEEL, _L.RIGHT_HEEL, _L.LEFT_FOOT_INDEX,
    _L.RIGHT_FOOT_INDEX)


#: Bones of constant length: the limbs (`triangulation.bones.LIMB_BONES`). The trunk bends,
#: the head turns, and MediaPipe's hip and shoulder widths and foot landmarks move with the
#: view, so holding those rigid made the fit worse on the tuning camera (see
#: ``scripts/evaluate_monocular.py``).
FIT_BONES: tuple[tuple[Landmark, Landmark], ...] = LIMB_BONES
#: Landmarks not fitted, and the fitted one each moves with.
FOLLOWS: dict[Landmark, Landmark] = {
    **{lm: _L.NOSE for lm in _L if lm <= _L.MOUTH_RIGHT and lm != _L.NOSE},
    **{lm: _L[f"{lm.side.upper()}_WRIST"] for lm in (
        _L.LEFT_PINKY, _L.RIGHT_PINKY, _L.LEFT_INDEX, _L.RIGHT_INDEX, _L.LEFT_THUMB,
        _L.RIGHT_THUMB)},
}
_J = {lm: i for i, lm in enumerate(FIT_LANDMARKS)}
_BA = np.array([_J[a] for a, _ in FIT_BONES])
_BB = np.array([_J[b] for _, b in FIT_BONES])
_HIPS = (_J[_L.LEFT_HIP], _J[_L.RIGHT_HIP])


@dataclass(frozen=True)
class FitSettings:
    """Typed settings of `fit_skeleton` (the tolerances of the module docstring's terms).

    image_m, bone_m, depth_m, root_m, contact_m : metres counted as one unit of cost.
    accel_m_s2 : acceleration counted as one unit.
    loss_scale : units beyond which a residual counts linearly (soft-L1).
    window_s, overlap_s : frames solved together, and solved but not kept on each side.
    max_iter : steps of each window's solve.
    length_max_tilt_deg, length_visibility : `take_bone_lengths`.
    """

    image_m: float = 0.01
    bone_m: float = 0.05
    depth_m: float = 0.08
    root_m: float = 0.03
    contact_m: float = 0.02
    accel_m_s2: float = 100.0
    loss_scale: float = 2.0
    window_s: float = 2.0
    overlap_s: float = 0.25
    max_iter: int = 20
    length_max_tilt_deg: float = 30.0
    length_visibility: float = 0.8

    def __post_init__(self) -> None:
        require_positive(self, ("image_m", "bone_m", "depth_m", "root_m", "contact_m",
                                "accel_m_s2", "loss_scale", "window_s", "length_max_tilt_deg",
                                "length_visibility"), prefix="skeleton fit ")
        if not self.overlap_s >= 0 or self.max_iter < 1 or self.length_max_tilt_deg >= 90:
            raise UsageError(f"skeleton fit: overlap_s >= 0, max_iter >= 1 and "
                             f"length_max_tilt_deg < 90 needed, got {self.overlap_s}, "
                             f"{self.max_iter}, {self.length_max_tilt_deg}")


@dataclass(frozen=True)
class Contacts:
    """Feet resting on a floor, for term (f).

    normal : ndarray of shape (3,); offset_m : float (the floor ``normal . x + offset = 0``).
    resting : ndarray of shape (F, 33), bool: landmarks resting on it in each frame.
    height_m : ndarray of shape (33,): each landmark's height over the floor when resting.
    """

    normal: FloatArray
    offset_m: float
    resting: BoolArray
    height_m: FloatArray


def rays(pixels: npt.ArrayLike, matrix: npt.ArrayLike) -> FloatArray:
    """Viewing rays (..., 3) with z = 1 of undistorted pixels (..., 2); NaN stays NaN."""
    px = np.asarray(pixels, dtype=np.float64)
    K = np.asarray(matrix, dtype=np.float64)
    return np.stack([(px[..., 0] - K[0, 2]) / K[0, 0], (px[..., 1] - K[1, 2]) / K[1, 1],
                     np.ones(px.shape[:-1])], axis=-1)


def _twins() -> npt.NDArray[np.int64]:
    index = {pair: k for k, pair in enumerate(FIT_BONES)}
    return np.array([index.get((mirror(a), mirror(b)), k) for k, (a, b) in enumerate(FIT_BONES)])


#: For each of `FIT_BONES`, the index of its left/right twin.
TWINS = _twins()


def symmetric(lengths: npt.ArrayLike) -> FloatArray:
    """Each bone's length (B,) averaged with its twin's; one side's where the other is NaN."""
    x = np.asarray(lengths, dtype=np.float64)
    y = x[TWINS]
    both = np.isfinite(x) & np.isfinite(y)
    return np.where(both, 0.5 * (x + y), np.where(np.isfinite(x), x, y))


def take_bone_lengths(pixels: npt.ArrayLike, visibility: npt.ArrayLike, placed: npt.ArrayLike,
                      matrix: npt.ArrayLike, settings: FitSettings | None = None) -> FloatArray:
    """Per-take length (metres) of each of `FIT_BONES`, at the placement's scale.

    A bone's length seen across the view is the lateral part of its ends' rays at their
    distances; where
    it lies nearly across the view (MediaPipe's depth tilts it out of the image plane by
    less than ``length_max_tilt_deg``, so the cosine that corrects for the tilt is close to
    1 and barely depends on MediaPipe's depth) that is its length, with the proportions the
    2D landmarks show rather than MediaPipe's average body. The median over those frames
    (where both ends have ``length_visibility``); left and right averaged; a bone seen
    across the view too rarely takes its twin's length, else the placed world landmarks'
    median (a shank seen only from the front, by a camera looking down).

    pixels : (F, 33, 2) undistorted; visibility : (F, 33); placed : (F, 33, 3) camera frame.
    Returns ndarray of shape (B,).
    """
    s = settings or FitSettings()
    p = np.asarray(placed, dtype=np.float64)
    v = np.nan_to_num(np.asarray(visibility, dtype=np.float64))
    r = rays(pixels, matrix)
    a = np.array([int(x) for x, _ in FIT_BONES])
    b = np.array([int(y) for _, y in FIT_BONES])
    # across the view: the 2D landmarks' rays at the placed depths, without the depth part
    seen = np.linalg.norm(r[:, a, :2] * p[:, a, 2:3] - r[:, b, :2] * p[:, b, 2:3], axis=-1)
    good = (v[:, a] >= s.length_visibility) & (v[:, b] >= s.length_visibility) \
        & np.isfinite(seen)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        world = np.nanmedian(np.linalg.norm(p[:, a] - p[:, b], axis=-1), axis=0)
    world_len = np.linalg.norm(p[:, a] - p[:, b], axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.sqrt(np.clip(1 - ((p[:, a, 2] - p[:, b, 2]) / world_len) ** 2, 0, 1))
    good &= cos > np.cos(np.radians(s.length_max_tilt_deg))
    across = np.full(len(FIT_BONES), np.nan)
    for k in range(len(FIT_BONES)):
        if good[:, k].sum() >= 10:
            across[k] = np.median(seen[good[:, k], k] / cos[good[:, k], k])
    out = symmetric(across)
    return np.where(np.isfinite(out), out, world)


@dataclass(frozen=True)
class _Problem:
    """Index structure of one window (variables are the fitted landmarks of placed frames)."""

    var: npt.NDArray[np.int64]  # (F, J), -1 where not a variable
    obs: npt.NDArray[np.int64]  # (n_obs,) variables with a 2D landmark
    obs_xy: FloatArray  # (n_obs, 2) normalised image coordinates
    obs_w: FloatArray  # (n_obs,)
    bone: npt.NDArray[np.int64]  # (n_bone, 2)
    bone_len: FloatArray  # (n_bone,)
    rel: npt.NDArray[np.int64]  # (n_rel, 3): joint, left hip, right hip
    rel_z: FloatArray  # (n_rel,) prior depth relative to the pelvis
    root: npt.NDArray[np.int64]  # (n_root, 2): hips
    root_z: FloatArray
    acc: npt.NDArray[np.int64]  # (n_acc, 3)
    contact: npt.NDArray[np.int64]  # (n_contact,)
    contact_h: FloatArray
    n: int


def _build(xy: FloatArray, w: FloatArray, placed: FloatArray, root_z: FloatArray,
           lengths: FloatArray, contacts: tuple[BoolArray, FloatArray] | None,
           s: FitSettings) -> _Problem:
    F, J = placed.shape[:2]
    have = np.isfinite(placed).all(-1)
    var = np.full((F, J), -1, dtype=np.int64)
    var[have] = np.arange(int(have.sum()))
    obs = have & np.isfinite(xy).all(-1) & (w > 0)
    fo, jo = np.nonzero(obs)
    weight = np.sqrt(w[fo, jo]) * root_z[fo] / s.image_m
    both = have[:, _BA] & have[:, _BB]
    bf, bk = np.nonzero(both)
    hips = have[:, _HIPS[0]] & have[:, _HIPS[1]]
    pel = 0.5 * (placed[:, _HIPS[0], 2] + placed[:, _HIPS[1], 2])
    rf, rj = np.nonzero(have & hips[:, None])  # the hips too: which of them is nearer
    root_ok = hips & np.isfinite(root_z)
    trip = have[:-2] & have[1:-1] & have[2:]
    tf, tj = np.nonzero(trip)
    if contacts is not None:
        rest, height = contacts
        cf, cj = np.nonzero(rest & have)
        c_var, c_h = var[cf, cj], height[cj]
    else:
        c_var, c_h = np.zeros(0, dtype=np.int64), np.zeros(0)
    return _Problem(
        var, var[fo, jo], xy[fo, jo], weight,
        np.stack([var[bf, _BA[bk]], var[bf, _BB[bk]]], axis=1), lengths[bk],
        np.stack([var[rf, rj], var[rf, _HIPS[0]], var[rf, _HIPS[1]]], axis=1),
        placed[rf, rj, 2] - pel[rf],
        np.stack([var[root_ok, _HIPS[0]], var[root_ok, _HIPS[1]]], axis=1), root_z[root_ok],
        np.stack([var[tf, tj], var[tf + 1, tj], var[tf + 2, tj]], axis=1), c_var, c_h,
        int(have.sum()))


def _cols(v: npt.NDArray[np.int64], axes=(0, 1, 2)) -> npt.NDArray[np.int64]:
    """Columns of coordinates ``axes`` of variables ``v`` (n,) -> (n, len(axes))."""
    return 3 * v[:, None] + np.asarray(axes)[None]


def _residuals(z: FloatArray, pr: _Problem, s: FitSettings, fps: float,
               floor: tuple[FloatArray, float] | None):
    """Residuals and sparse Jacobian of terms (a)-(f) at ``z`` (3 n,)."""
    X = z.reshape(-1, 3)
    R, rows, cols, vals = [], [], [], []

    def put(res, *entries):
        """Residuals ``res`` and their Jacobian entries (rows within res, cols, values)."""
        base = sum(x.size for x in R)
        R.append(res)
        for r, c, v in entries:
            rows.append(np.asarray(r).ravel() + base)
            cols.append(np.asarray(c).ravel())
            vals.append(np.asarray(v).ravel())

    # (a) image: w (x / z - xn), w (y / z - yn)
    P = X[pr.obs]
    zz = P[:, 2]
    n = len(pr.obs)
    for axis in (0, 1):
        res = pr.obs_w * (P[:, axis] / zz - pr.obs_xy[:, axis])
        d = np.stack([pr.obs_w / zz, -pr.obs_w * P[:, axis] / zz ** 2], axis=1)
        put(res, (np.repeat(np.arange(n), 2), _cols(pr.obs, (axis, 2)), d))
    # (b) bones
    dv = X[pr.bone[:, 0]] - X[pr.bone[:, 1]]
    norm = np.linalg.norm(dv, axis=1)
    u = dv / np.maximum(norm, 1e-9)[:, None] / s.bone_m
    m = len(norm)
    put((norm - pr.bone_len) / s.bone_m,
        (np.repeat(np.arange(m), 6), np.concatenate([_cols(pr.bone[:, 0]),
                                                     _cols(pr.bone[:, 1])], axis=1),
         np.concatenate([u, -u], axis=1)))
    # (c) depth relative to the pelvis
    rel = X[pr.rel[:, 0], 2] - 0.5 * (X[pr.rel[:, 1], 2] + X[pr.rel[:, 2], 2])
    k = len(rel)
    put((rel - pr.rel_z) / s.depth_m,
        (np.repeat(np.arange(k), 3), 3 * pr.rel + 2, np.tile([1.0, -0.5, -0.5], k) / s.depth_m))
    # (d) the pelvis's distance
    pz = 0.5 * (X[pr.root[:, 0], 2] + X[pr.root[:, 1], 2])
    q = len(pz)
    put((pz - pr.root_z) / s.root_m,
        (np.repeat(np.arange(q), 2), 3 * pr.root + 2, np.full(2 * q, 0.5 / s.root_m)))
    # (e) second differences
    acc = s.accel_m_s2 / fps ** 2
    a = (X[pr.acc[:, 0]] - 2 * X[pr.acc[:, 1]] + X[pr.acc[:, 2]]).ravel() / acc
    idx = np.arange(a.size)
    put(a, *((idx, _cols(pr.acc[:, t]), np.full(a.size, coef / acc))
             for t, coef in enumerate((1.0, -2.0, 1.0))))
    # (f) resting feet
    if floor is not None and len(pr.contact):
        normal, offset = floor
        h = X[pr.contact] @ normal + offset
        c = len(h)
        put((h - pr.contact_h) / s.contact_m,
            (np.repeat(np.arange(c), 3), _cols(pr.contact), np.tile(normal, c) / s.contact_m))
    r = np.concatenate(R)
    J = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                   shape=(r.size, z.size)).tocsr()
    return r, J


def _solve(xy, w, placed, root_z, lengths, contacts: Contacts | None, fps, s: FitSettings):
    rest = None
    floor = None
    if contacts is not None:
        fit_idx = [int(j) for j in FIT_LANDMARKS]
        rest = (contacts.resting[:, fit_idx], contacts.height_m[fit_idx])
        floor = (contacts.normal, contacts.offset_m)
    pr = _build(xy, w, placed, root_z, lengths, rest, s)
    if pr.n == 0:
        return placed
    # start on the viewing rays at the placed depths: the image terms then start at zero and
    # the solve only has to settle depth (from the placed points it lands in worse minima)
    on_ray = np.concatenate([xy, np.ones((*xy.shape[:2], 1))], axis=-1) * placed[..., 2:3]
    start = np.where(np.isfinite(on_ray).all(-1, keepdims=True), on_ray, placed)
    z0 = start[pr.var >= 0].ravel()
    z = minimise_soft_l1(lambda z: _residuals(z, pr, s, fps, floor), z0, s.loss_scale,
                         s.max_iter)
    out = np.full_like(placed, np.nan)
    out[pr.var >= 0] = z.reshape(-1, 3)
    return out


def fit_skeleton(pixels: npt.ArrayLike, visibility: npt.ArrayLike, placed: npt.ArrayLike,
                 root_depth_m: npt.ArrayLike, matrix: npt.ArrayLike, fps: float,
                 lengths: npt.ArrayLike, contacts: Contacts | None = None,
                 settings: FitSettings | None = None) -> FloatArray:
    """Fit the take's skeleton (module docstring) in overlapping windows.

    Parameters
    ----------
    pixels : array of shape (F, 33, 2)
        Undistorted 2D landmarks; NaN where unseen.
    visibility : array of shape (F, 33)
    placed : array of shape (F, 33, 3)
        The placed world landmarks (camera frame, `monocular.placement`): the start and the
        depth prior; NaN frames are left out.
    root_depth_m : array of shape (F,)
        The pelvis's distance to hold (term d), e.g. the placement's, smoothed.
    matrix : array of shape (3, 3)
    fps : float
    lengths : array of shape (B,)
        `FIT_BONES` lengths (`take_bone_lengths`).
    contacts : Contacts, optional
        Resting feet and their floor (term f).
    settings : FitSettings, optional

    Returns
    -------
    points : ndarray of shape (F, 33, 3)
        Camera frame; the landmarks of `FOLLOWS` moved with the one they hang from.
    """
    s = settings or FitSettings()
    pl = np.asarray(placed, dtype=np.float64)
    F = pl.shape[0]
    px = np.asarray(pixels, dtype=np.float64)
    vis = np.nan_to_num(np.asarray(visibility, dtype=np.float64))
    if pl.shape != (F, len(Landmark), 3) or px.shape != (F, len(Landmark), 2) \
            or vis.shape != (F, len(Landmark)):
        raise ValueError(f"placed (F, 33, 3), pixels (F, 33, 2) and visibility (F, 33) "
                         f"expected; got {pl.shape}, {px.shape}, {vis.shape}")
    if not fps > 0:
        raise UsageError(f"fps must be positive, got {fps}")
    fit = [int(j) for j in FIT_LANDMARKS]
    xy = rays(px, matrix)[..., :2][:, fit]
    root = np.asarray(root_depth_m, dtype=np.float64)
    L = np.asarray(lengths, dtype=np.float64)
    step = max(1, round(s.window_s * fps))
    margin = round(s.overlap_s * fps)
    got = np.full((F, len(fit), 3), np.nan)
    for lo in range(0, F, step):
        hi = min(F, lo + step)
        a, b = max(0, lo - margin), min(F, hi + margin)
        c = None if contacts is None else Contacts(
            contacts.normal, contacts.offset_m, contacts.resting[a:b], contacts.height_m)
        sol = _solve(xy[a:b], vis[a:b, fit], pl[a:b, fit], root[a:b], L, c, fps, s)
        got[lo:hi] = sol[lo - a:hi - a]
    out = pl.copy()
    out[:, fit] = got
    for lm, parent in FOLLOWS.items():
        out[:, lm] = pl[:, lm] + (out[:, parent] - pl[:, parent])
    return out
