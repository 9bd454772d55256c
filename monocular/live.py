"""A single-camera take in 3D as it is recorded (``iaso record`` with one source): each
instant placed, fitted and put in the room frame at once, causally.

Per instant: left and right put back where MediaPipe flipped them (`monocular.labels`,
causally), the world landmarks placed in the camera frame (`monocular.placement`, one
frame), the skeleton fitted to that frame alone (`fit_frame`: the terms of
`monocular.skeleton_fit` without the take, plus the position a constant-velocity prediction
from the two previous instants expects, a few dense Gauss-Newton steps on 51 unknowns), the
bone lengths the take has shown so far, and the floor estimated so far:

* until the feet have rested long enough to fit one, a provisional floor: the trunk's mean
  direction as up, through the lowest foot landmark seen;
* every ``refit_s`` of the take (less often once it settles), `monocular.floor.fit_floor`
  on the instants kept (at most ``history_s``, decimated to ``history_fps``), and the room
  frame follows it from then on. A live take (``background``) fits on a thread of its own
  and takes the new floor up at the first instant after the fit is done: on the take's
  thread, the first fit (which imports ``scipy.signal``) held the instants back a second.

`iaso process` fits the floor and the skeleton on the whole take afterwards; what was written
live says in ``session.json`` that it used the floor as it was known at each instant.
"""

from __future__ import annotations

import math
import threading
from collections import deque
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from iaso.errors import UsageError, require_positive
from iaso.skeleton import Landmark
from monocular.camera import MonoCamera
from monocular.floor import (
    FOOT_POINTS,
    Floor,
    FloorError,
    FloorSettings,
    RoomFrame,
    fit_floor,
    room_frame,
    up_prior,
)
from monocular.labels import LiveLabels
from monocular.placement import place_body
from monocular.skeleton_fit import (
    FIT_BONES,
    FIT_LANDMARKS,
    FOLLOWS,
    FitSettings,
    rays,
    symmetric,
)
from monocular.stature import LiveStature, check_height

FloatArray = npt.NDArray[np.float64]

_FIT = np.array([int(j) for j in FIT_LANDMARKS])
_J = {int(lm): i for i, lm in enumerate(FIT_LANDMARKS)}
_BA = np.array([_J[int(a)] for a, _ in FIT_BONES])
_BB = np.array([_J[int(b)] for _, b in FIT_BONES])
_LH, _RH = _J[int(Landmark.LEFT_HIP)], _J[int(Landmark.RIGHT_HIP)]
_WA = np.array([int(a) for a, _ in FIT_BONES])
#: The longest a settled live floor waits before it is fitted again (seconds of take).
MAX_REFIT_S = 30.0
_WB = np.array([int(b) for _, b in FIT_BONES])


@dataclass(frozen=True)
class LiveSettings:
    """Typed settings of `LiveMonocular`.

    fit : the per-instant fit's tolerances (`monocular.skeleton_fit.FitSettings`); None:
        the placed world landmarks as they are.
    floor : the floor fit's settings.
    iterations : Gauss-Newton steps per instant.
    refit_s : take time between floor fits; history_s, history_fps : instants kept for them.
    root_alpha : weight of the newest pelvis distance in its alpha-beta filter (beta =
        alpha^2 / 2, critically damped).
    subject_height_m : the person's measured height: MediaPipe's average-sized skeleton is
        scaled to it as the take goes (`monocular.stature.LiveStature`); None keeps its size.
    """

    fit: FitSettings | None = field(default_factory=FitSettings)
    floor: FloorSettings = field(default_factory=FloorSettings)
    iterations: int = 3
    refit_s: float = 1.0
    history_s: float = 60.0
    history_fps: float = 10.0
    root_alpha: float = 0.3
    subject_height_m: float | None = None

    def __post_init__(self) -> None:
        require_positive(self, ("refit_s", "history_s", "history_fps", "root_alpha"),
                         prefix="live monocular ")
        if self.subject_height_m is not None:
            check_height(self.subject_height_m, "live monocular: subject_height_m")
        if self.iterations < 1 or self.root_alpha > 1:
            raise UsageError(f"live monocular: iterations >= 1 and root_alpha <= 1 needed, "
                             f"got {self.iterations}, {self.root_alpha}")


def fit_frame(xy: FloatArray, weights: FloatArray, placed: FloatArray, root_z: float,
              lengths: FloatArray, prediction: FloatArray | None, dt_s: float,
              s: FitSettings, iterations: int = 3) -> FloatArray:
    """One instant's skeleton (J = len(FIT_LANDMARKS), camera frame).

    Live, the 2D landmarks are taken as exact: each joint stays on its viewing ray (through
    the placed point where MediaPipe did not see it) and only its distance ``z`` is solved
    for, J unknowns: the terms of `monocular.skeleton_fit` (b)-(d) and, for (e), the
    position a constant-velocity prediction expects. Gauss-Newton with soft-L1 weights.

    Parameters
    ----------
    xy : ndarray of shape (J, 2): normalised image coordinates (NaN: unseen).
    weights : ndarray of shape (J,): visibility.
    placed : ndarray of shape (J, 3): the placed world landmarks (start and depth prior).
    root_z : float: the pelvis distance to hold.
    lengths : ndarray of shape (B,): `FIT_BONES` lengths.
    prediction : ndarray of shape (J, 3) or None: where constant velocity puts each joint.
    dt_s : float: time since the previous instant (the prediction's horizon).
    s : FitSettings; iterations : Gauss-Newton steps.

    Returns
    -------
    ndarray of shape (J, 3); the placed points where the frame cannot be fitted.
    """
    J = len(FIT_LANDMARKS)
    seen = np.isfinite(xy).all(-1) & (weights > 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        ray = np.where(seen[:, None], np.column_stack([np.nan_to_num(xy), np.ones(J)]),
                       placed / placed[:, 2:3])
    z = placed[:, 2].copy()
    if not (np.isfinite(ray).all() and np.isfinite(z).all() and math.isfinite(root_z)):
        return placed
    rel_prior = placed[:, 2] - 0.5 * (placed[_LH, 2] + placed[_RH, 2])
    pred_sd = max(s.accel_m_s2 * dt_s ** 2, 1e-4)
    B = len(lengths)
    hips = np.zeros(J)
    hips[[_LH, _RH]] = 0.5
    D = (np.eye(J) - hips[None, :]) / s.depth_m  # (c): z_j - pelvis
    blocks = [D, hips[None, :] / s.root_m]  # (d): the pelvis's distance
    fixed = np.concatenate([np.zeros(B), -rel_prior / s.depth_m, [-root_z / s.root_m]])
    if prediction is not None:  # (e): r_j z_j - prediction_j, three rows a joint
        P = np.zeros((3 * J, J))
        P[np.arange(3 * J), np.repeat(np.arange(J), 3)] = ray.ravel() / pred_sd
        blocks.append(P)
        fixed = np.concatenate([fixed, -prediction.ravel() / pred_sd])
    linear = np.vstack(blocks)
    rows_b = np.arange(B)
    for _ in range(iterations):
        d = ray[_BA] * z[_BA, None] - ray[_BB] * z[_BB, None]  # (b) bones
        n = np.linalg.norm(d, axis=1)
        u = d / np.maximum(n, 1e-9)[:, None]
        A = np.vstack([np.zeros((B, J)), linear])
        A[rows_b, _BA] = (u * ray[_BA]).sum(axis=1) / s.bone_m  # one of each end a row
        A[rows_b, _BB] = -(u * ray[_BB]).sum(axis=1) / s.bone_m
        r = np.concatenate([(n - lengths) / s.bone_m, linear @ z]) + fixed
        wt = 1.0 / np.sqrt(1.0 + (r / s.loss_scale) ** 2)  # soft-L1 weights
        Aw = A * wt[:, None]
        H = Aw.T @ A
        z = z - np.linalg.solve(H + 1e-9 * np.eye(J), Aw.T @ r)
    return ray * z[:, None]


class _Lengths:
    """The take's bone lengths so far, as `monocular.skeleton_fit.take_bone_lengths` finds
    them (over a bounded history); the instant's world landmarks until a bone has been seen
    across the view often enough."""

    def __init__(self, s: FitSettings, keep: int):
        self.s = s
        self.seen: list[deque] = [deque(maxlen=keep) for _ in FIT_BONES]
        self._cache = np.full(len(FIT_BONES), np.nan)
        self._count = 0
        self._min_cos = math.cos(math.radians(s.length_max_tilt_deg))

    def update(self, r: FloatArray, placed: FloatArray, vis: FloatArray) -> FloatArray:
        across = np.linalg.norm(r[_WA, :2] * placed[_WA, 2:3] - r[_WB, :2] * placed[_WB, 2:3],
                                axis=1)
        world = np.linalg.norm(placed[_WA] - placed[_WB], axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            cos = np.sqrt(np.clip(1 - ((placed[_WA, 2] - placed[_WB, 2]) / world) ** 2, 0, 1))
        good = (vis[_WA] >= self.s.length_visibility) & (vis[_WB] >= self.s.length_visibility) \
            & np.isfinite(across) & (cos > self._min_cos)
        for k in np.flatnonzero(good):
            self.seen[k].append(across[k] / cos[k])
        if self._count % 30 == 0:  # medians about once a second
            self._cache = symmetric([np.median(q) if len(q) >= 10 else np.nan
                                     for q in self.seen])
        self._count += 1
        return np.where(np.isfinite(self._cache), self._cache, world)


class LiveMonocular:
    """Causal single-camera 3D (module docstring); one `update` per instant. ``background``:
    floor fits after the first on a thread (a live take); False: each on the caller's
    thread, at its instant (a file read as fast as possible: the same answer every run)."""

    def __init__(self, camera: MonoCamera, settings: LiveSettings | None = None, *,
                 background: bool = False):
        self.camera = camera
        self.s = settings or LiveSettings()
        self.background = background
        self._fitting: threading.Thread | None = None
        self._fitted: tuple[Floor | None, bool] | BaseException | None = None
        self.floor: Floor | None = None
        self.room: RoomFrame | None = None
        self.provisional = True
        self.floor_fits = 0
        self._history: deque = deque(maxlen=max(1, round(self.s.history_s
                                                          * self.s.history_fps)))
        self._last_kept = -math.inf
        self._last_refit = -math.inf
        self._refit_every = self.s.refit_s
        self._root: float | None = None
        self._root_v = 0.0
        self._root_t = -math.inf
        self._placement = None
        self._prev: list[tuple[float, FloatArray]] = []
        self._labels = LiveLabels()
        fit = self.s.fit or FitSettings()
        self._lengths = _Lengths(fit, keep=3000)
        self._stature = None if self.s.subject_height_m is None else \
            LiveStature(self.s.subject_height_m)

    @property
    def world_frame(self) -> str:
        name = self.camera.camera.name
        return (f"room frame from one camera ({name}), floor estimated live from the feet "
                f"resting (refined during the take; iaso process fits it on the whole take); "
                f"origin on the floor below the camera, x along its view, y to its left, z "
                f"up, metres; intrinsics {self.camera.source}")

    def update(self, time_s: float, keypoints: npt.ArrayLike, world: npt.ArrayLike
               ) -> FloatArray:
        """Room-frame landmarks (33, 3) of one instant; NaN when the person cannot be placed.

        keypoints : (33, 3) pixel x, y (distorted, as seen), visibility; world : (33, 3).
        """
        cam = self.camera.camera
        kp, wl = self._labels.update(np.asarray(keypoints, dtype=np.float64),
                                     np.asarray(world, dtype=np.float64))
        if self._stature is not None and (scale := self._stature.update(wl)) is not None:
            wl = wl * scale
        px = cam.undistort_points(kp[None, :, :2])
        vis = np.nan_to_num(kp[None, :, 2])
        placement = place_body(wl[None], px, vis, cam.matrix, start=self._placement,
                               iterations=8 if self._placement is None else 3)
        if not placement.placed[0]:
            self._prev.clear()
            self._placement = None
            return np.full((len(Landmark), 3), np.nan)
        self._placement = placement
        placed = placement.apply(wl[None])[0]
        points = self._fit(time_s, px[0], vis[0], placed)
        self._keep(time_s, points, vis[0])
        if self.room is None:
            return points  # camera frame until the first floor (the first instant only)
        return self.room.to_room(points)

    def _fit(self, time_s: float, px: FloatArray, vis: FloatArray, placed: FloatArray
             ) -> FloatArray:
        s = self.s.fit
        r = rays(px, self.camera.camera.matrix)
        lengths = self._lengths.update(r, placed, vis)
        if s is None:
            return placed
        pelvis = 0.5 * (placed[Landmark.LEFT_HIP, 2] + placed[Landmark.RIGHT_HIP, 2])
        self._root_distance(time_s, pelvis)
        pred, dt = None, 1.0
        if len(self._prev) == 2:
            (t0, x0), (t1, x1) = self._prev
            dt = time_s - t1
            if 0 < dt < 0.5 and t1 > t0:
                pred = x1 + (x1 - x0) * dt / (t1 - t0)
        got = fit_frame(r[_FIT, :2], vis[_FIT], placed[_FIT], self._root, lengths, pred,
                        dt, s, self.s.iterations)
        self._prev = [*self._prev[-1:], (time_s, got)]
        out = placed.copy()
        out[_FIT] = got
        for lm, parent in FOLLOWS.items():
            out[lm] = placed[lm] + (out[parent] - placed[parent])
        return out

    def _root_distance(self, time_s: float, pelvis: float) -> None:
        """The pelvis distance the fit holds: an alpha-beta filter of the placement's (the
        placement jitters; a plain running mean would lag a person walking at the camera)."""
        a = self.s.root_alpha
        if self._root is None or not 0 < time_s - self._root_t < 0.5:
            self._root, self._root_v = pelvis, 0.0
        else:
            dt = time_s - self._root_t
            pred = self._root + self._root_v * dt
            self._root = pred + a * (pelvis - pred)
            self._root_v += a * a / 2 * (pelvis - pred) / dt
        self._root_t = time_s

    def _keep(self, time_s: float, points: FloatArray, vis: FloatArray) -> None:
        if time_s - self._last_kept >= 1.0 / self.s.history_fps:
            feet = [int(j) for j in FOOT_POINTS]
            kept = points.copy()
            kept[feet] = np.where((vis[feet] >= self.s.floor.min_visibility)[:, None],
                                  kept[feet], np.nan)  # hidden feet are no contacts
            self._history.append(kept)
            self._last_kept = time_s
        self._collect()
        if self.room is None or time_s - self._last_refit >= self._refit_every:
            self._last_refit = time_s
            self._refit()

    def _refit(self) -> None:
        """Fit the floor again: at once, or on a thread when ``background`` (one fit at a
        time), but for the take's first instant (its provisional floor, the room frame from
        the start)."""
        if not self.background or len(self._history) == 1:
            self._take_up(*_next_floor(np.stack(self._history), self.s))
        elif self._fitting is None:
            pts = np.stack(self._history)

            def fit() -> None:
                try:
                    self._fitted = _next_floor(pts, self.s)
                except BaseException as err:  # raised again on the take's thread
                    self._fitted = err

            self._fitting = threading.Thread(target=fit, name="floor-fit", daemon=True)
            self._fitting.start()

    def finish_fit(self, timeout_s: float | None = None) -> None:
        """Wait (up to ``timeout_s``) for the floor fit running beside the take, and use its
        floor from the next instant on (the take's end, for its summary)."""
        if self._fitting is not None:
            self._fitting.join(timeout_s)
        self._collect()

    def _collect(self) -> None:
        """Take up the floor of a background fit that is done."""
        if self._fitting is not None and not self._fitting.is_alive():
            self._fitting, fitted = None, self._fitted
            if isinstance(fitted, BaseException):
                raise fitted  # a bug in the fit ends the take, as on the take's thread
            self._take_up(*fitted)

    def _take_up(self, floor: Floor | None, fitted: bool) -> None:
        """Use ``floor`` from now on: one fitted on the contacts (``fitted``; once a fit
        barely moves it, 1 deg and 1 cm, the next comes twice as late, at most every
        ``MAX_REFIT_S``: a settled floor costs next to nothing), or a provisional one, which
        never replaces a fitted floor."""
        if not fitted:
            if floor is None or (self.floor is not None and not self.provisional):
                return
        else:
            old = None if self.provisional else self.floor
            settled = old is not None and abs(old.offset_m - floor.offset_m) < 0.01 and \
                float(old.normal @ floor.normal) > math.cos(math.radians(1.0))
            self._refit_every = min(2 * self._refit_every, MAX_REFIT_S) if settled \
                else self.s.refit_s
            self.provisional = False
            self.floor_fits += 1
        self.floor = floor
        self.room = room_frame(floor)

    def summary(self) -> dict:
        """JSON-ready: the floor the take ended with and how it was found (a fit still
        running beside the take is waited for)."""
        self.finish_fit()
        out = {"floor": self.floor.summary() if self.floor is not None else None,
               "floor_provisional": self.provisional, "floor_fits": self.floor_fits,
               "intrinsics": self.camera.to_dict(), **self.camera.uncertainty()}
        if self._stature is not None:
            scale = self._stature.scale
            out["height_scale"] = None if scale is None else round(scale, 4)
        return out


def _next_floor(points: FloatArray, s: LiveSettings) -> tuple[Floor | None, bool]:
    """The floor fitted on the instants kept (True), else the provisional one (False; None
    when there is none)."""
    try:
        return fit_floor(points, s.history_fps, s.floor), True
    except FloorError:
        return _provisional(points, s.floor), False


def _provisional(points: FloatArray, s: FloorSettings) -> Floor | None:
    """Up from the trunk, through the lowest foot landmark seen (before any contact fit)."""
    try:
        n, _, prior = up_prior(points, s)
    except FloorError:
        return None
    feet = points[:, [int(j) for j in FOOT_POINTS]].reshape(-1, 3)
    feet = feet[np.isfinite(feet).all(-1)]
    if feet.size == 0:
        return None
    offset = -float(np.min(feet @ n))
    if offset <= 0:
        return None
    contacts = np.zeros((points.shape[0], len(FOOT_POINTS)), dtype=bool)
    return Floor(n, offset, contacts, float("nan"), f"provisional: {prior}", 0.0)
