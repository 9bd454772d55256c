"""The floor under a single-camera take, from where the feet rest, and the room frame on it.

A foot that carries weight rests on the floor: its heel and toe landmarks are the lowest
points of the body and barely move. Over a take those contacts sample the floor plane, in
the camera's frame. The fit (all vectorised; a few passes):

1. an up direction to start from (and to hold the normal to, softly, when the contacts do
   not spread enough to tilt a plane): the body's axis (mid-ankles to mid-shoulders) in the
   frames where it stands straight (`kinematics.angles`: knees and hips extended), else the
   trunk's mean direction, weaker;
2. contacts: per frame, the heel and toe landmarks that move slower than ``max_speed_m_s``
   and lie within ``foot_band_m`` of that frame's lowest (someone standing, walking or
   sitting has a foot on the floor), and, once a plane is fitted, within
   ``contact_band_m`` of it;
3. the plane ``n . x + d = 0`` minimising the contacts' squared heights plus the squared
   tilt from the start direction over its prior (``prior_deg``, one sigma): a 2x2 solve in
   the plane's tangent, repeated from the new normal; then 2 and 3 again;
4. checks: the contacts' robust height spread (``max_rms_m``); for `camera_moved`, the
   lowest foot's height in the first and last thirds of the take (a camera that moves
   during the take sees the floor move, and the feet leave the plane fitted to all of it,
   ``max_drift_m``) and the floor's tilt from the body's vertical (``max_tilt_deg``); and,
   for `floor_uncertain`, the normal's own uncertainty from the solve (``max_tilt_sd_deg``):
   feet that rest in one or two places (a person balancing, or sitting through the take)
   cannot tilt a plane, and the result then leans on the body's vertical, which a person
   not standing straight does not give to better than 10-20 degrees.

The room frame: z up along the floor normal, origin on the floor below the camera, x the
camera's viewing direction along the floor, y = z x x (to the left, seen from the camera),
metres. Right-handed, like ROS's base frames (REP 103).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from iaso.errors import IasoError, UsageError, require_positive, require_unit
from iaso.skeleton import Landmark
from iaso.stats import robust_sd
from kinematics.angles import ANGLE_NAMES, joint_angles
from triangulation.filters import butterworth_zero_phase

FloatArray = npt.NDArray[np.float64]

_L = Landmark
#: Landmarks that touch the floor under a standing foot.
FOOT_POINTS: tuple[Landmark, ...] = (_L.LEFT_HEEL, _L.RIGHT_HEEL, _L.LEFT_FOOT_INDEX,
                                     _L.RIGHT_FOOT_INDEX)
#: Knee and hip flexion below this (degrees) on both sides: the body stands straight.
STRAIGHT_DEG = 20.0
_HEELS = (_L.LEFT_HEEL, _L.RIGHT_HEEL)
_STRAIGHT = [ANGLE_NAMES.index(f"{s}_{j}_flexion_deg") for s in ("left", "right")
             for j in ("knee", "hip")]


class FloorError(IasoError):
    """No floor could be fitted to the take (too few foot contacts, or they do not lie on
    one plane); the caller keeps the camera frame and says why."""


@dataclass(frozen=True)
class FloorSettings:
    """Typed settings of `fit_floor` (see the module docstring for each step)."""

    contact_band_m: float = 0.06
    foot_band_m: float = 0.03
    max_speed_m_s: float = 0.5
    prior_deg: float = 8.0
    trunk_prior_deg: float = 15.0
    depth_sigma_m: float = 0.1
    bin_s: float = 0.5
    min_contacts: int = 8
    min_visibility: float = 0.5
    max_rms_m: float = 0.08
    max_drift_m: float = 0.15
    max_tilt_deg: float = 30.0
    max_tilt_sd_deg: float = 7.0
    passes: int = 3

    def __post_init__(self) -> None:
        require_positive(self, ("contact_band_m", "foot_band_m", "max_speed_m_s", "prior_deg",
                                "trunk_prior_deg", "depth_sigma_m", "bin_s", "max_rms_m",
                                "max_drift_m", "max_tilt_deg", "max_tilt_sd_deg"),
                         prefix="floor ")
        require_unit(self, ("min_visibility",))
        if self.min_contacts < 3 or self.passes < 1:
            raise UsageError(f"floor min_contacts must be >= 3 and passes >= 1, got "
                             f"{self.min_contacts} and {self.passes}")


@dataclass(frozen=True)
class Floor:
    """A floor plane ``normal . x + offset_m = 0`` in the camera frame.

    normal : ndarray of shape (3,), unit, pointing up (towards the camera's side).
    offset_m : the camera's height above the floor (the camera centre is the origin).
    contacts : ndarray of shape (F, 4), bool: `FOOT_POINTS` used as contacts per frame.
    rms_m : robust spread (1.4826 MAD) of the contacts' heights.
    prior : how the starting up direction was found.
    tilt_from_prior_deg : angle between the fitted normal and that direction.
    drift_m : how far the feet of the first or last third of the take stand from this floor
        (`_drift`; None: not measured).
    tilt_sd_deg : the normal's uncertainty (1 sigma, degrees) from the contacts' spread and
        the prior (step 3): large when the feet rest in few places (NaN: not estimated).
    """

    normal: FloatArray
    offset_m: float
    contacts: npt.NDArray[np.bool_]
    rms_m: float
    prior: str
    tilt_from_prior_deg: float
    drift_m: float | None = None
    tilt_sd_deg: float = float("nan")

    @property
    def camera_height_m(self) -> float:
        return self.offset_m

    def height(self, points: FloatArray) -> FloatArray:
        """Height above the floor of camera-frame points (..., 3) -> (...)."""
        return np.asarray(points, dtype=np.float64) @ self.normal + self.offset_m

    def summary(self) -> dict:
        """JSON-ready figures for ``session.json``."""
        def r(v, n=3):
            return None if v is None or not math.isfinite(v) else round(float(v), n)
        return {"normal_camera": [r(v, 4) for v in self.normal],
                "camera_height_m": r(self.offset_m), "contacts": int(self.contacts.sum()),
                "contact_rms_m": r(self.rms_m), "up_prior": self.prior,
                "tilt_from_prior_deg": r(self.tilt_from_prior_deg, 1),
                "drift_m": r(self.drift_m), "tilt_sd_deg": r(self.tilt_sd_deg, 1)}


@dataclass(frozen=True)
class RoomFrame:
    """Camera frame -> room frame: ``x_room = rotation @ (x_cam - origin)``.

    rotation : ndarray of shape (3, 3), rows the room's x (view along the floor), y (left)
        and z (up) in camera coordinates; origin : ndarray of shape (3,), the floor point
        below the camera, camera coordinates.
    """

    rotation: FloatArray
    origin: FloatArray

    def to_room(self, points: FloatArray) -> FloatArray:
        """Camera-frame points (..., 3) -> room frame (..., 3)."""
        return (np.asarray(points, dtype=np.float64) - self.origin) @ self.rotation.T

    def to_camera(self, points: FloatArray) -> FloatArray:
        """Room-frame points (..., 3) -> camera frame (the inverse of `to_room`)."""
        return np.asarray(points, dtype=np.float64) @ self.rotation + self.origin

    def direction_to_room(self, vectors: FloatArray) -> FloatArray:
        """Camera-frame directions (..., 3) -> room frame."""
        return np.asarray(vectors, dtype=np.float64) @ self.rotation.T


def _unit(v: FloatArray) -> FloatArray:
    with np.errstate(invalid="ignore", divide="ignore"):
        return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _mid(p: FloatArray, a: Landmark, b: Landmark) -> FloatArray:
    return 0.5 * (p[:, a] + p[:, b])


def up_prior(points: FloatArray, settings: FloorSettings | None = None
             ) -> tuple[FloatArray, float, str]:
    """Step 1: a starting up direction (3,), its 1-sigma (radians) and how it was found.

    points : ndarray of shape (F, 33, 3), camera frame. `FloorError` when no frame has a
    trunk.
    """
    s = settings or FloorSettings()
    p = np.asarray(points, dtype=np.float64)
    angles = joint_angles(p, "-y")  # knee/hip flexion do not use the up axis
    straight = (np.abs(angles[:, _STRAIGHT]) < STRAIGHT_DEG).all(axis=1)
    shoulders = _mid(p, _L.LEFT_SHOULDER, _L.RIGHT_SHOULDER)
    axis = shoulders - _mid(p, _L.LEFT_ANKLE, _L.RIGHT_ANKLE)
    body = _unit(axis[straight & np.isfinite(axis).all(-1)])
    if len(body) >= 3:
        return (_unit(body.mean(axis=0)), math.radians(s.prior_deg),
                f"body standing straight ({len(body)} frames)")
    trunk = _unit(shoulders - _mid(p, _L.LEFT_HIP, _L.RIGHT_HIP))
    trunk = trunk[np.isfinite(trunk).all(-1)]
    if len(trunk) == 0:
        raise FloorError("no frame shows the trunk, so no up direction")
    return (_unit(trunk.mean(axis=0)), math.radians(s.trunk_prior_deg),
            f"trunk direction ({len(trunk)} frames; nobody stood straight)")


def _tangent(n: FloatArray) -> FloatArray:
    """Two unit vectors (2, 3) perpendicular to n and to each other."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = _unit(np.cross(n, helper))
    return np.stack([e1, np.cross(n, e1)])


def _plane(pts: FloatArray, heel: npt.NDArray[np.bool_], n0: FloatArray, sigma_rad: float,
           sigma_h: float, sigma_depth: float, steps: int = 4) -> tuple[FloatArray, float, float]:
    """Step 3: unit normal (3,), offset and tilt uncertainty (radians, 1 sigma) of the plane
    through camera-frame ``pts`` (N, 3), held to ``n0`` by a tilt prior of ``sigma_rad``.

    A point's height is uncertain by ``sigma_h`` plus its depth's uncertainty
    ``sigma_depth`` (one camera sees distance far worse than direction) times the cosine
    between its viewing ray and the normal. Heel landmarks (``heel``, (N,)) sit higher over
    the floor than toe landmarks by an unknown amount, solved with the plane, so that a foot
    seen in one place does not tilt it along its length."""
    ray = _unit(pts)
    n = n0
    centre = pts.mean(axis=0)
    q = pts - centre
    kind = heel.astype(np.float64) - heel.mean()
    tilt_sd = sigma_rad
    for _ in range(steps):
        E = _tangent(n)  # tilt n -> n + a e1 + b e2
        sd = np.sqrt(sigma_h ** 2 + (sigma_depth * (ray @ n)) ** 2)[:, None]
        A = np.column_stack([q @ E.T, np.ones(len(q)), kind]) / sd  # (N, 4)
        r = (q @ n) / sd[:, 0]
        prior = np.zeros((4, 4))
        prior[:2, :2] = np.eye(2) / sigma_rad ** 2
        H = A.T @ A + prior + 1e-9 * np.eye(4)
        g = A.T @ r
        g[:2] += (E @ (n - n0)) / sigma_rad ** 2  # the prior acts on the whole normal
        step = -np.linalg.solve(H, g)
        n = _unit(n + step[:2] @ E)
        centre = centre - step[2] * n  # the plane's offset moves with the solve
        q = pts - centre
        tilt_sd = float(np.sqrt(np.linalg.eigvalsh(np.linalg.inv(H)[:2, :2]).max()))
    return n, float(-centre @ n), tilt_sd


def _speeds(points: FloatArray, fps: float) -> FloatArray:
    """Speed (m/s) of each foot point (F, 4), from 3 Hz low-passed positions."""
    cut = min(3.0, 0.4 * fps)
    p = butterworth_zero_phase(points, fps, cut) if points.shape[0] >= 3 else points
    v = np.gradient(p, axis=0) * fps if points.shape[0] >= 2 else np.zeros_like(p)
    return np.linalg.norm(v, axis=-1)


def _binned(feet: FloatArray, contacts: npt.NDArray[np.bool_], frames_per_bin: int
            ) -> tuple[FloatArray, npt.NDArray[np.bool_]]:
    """Mean position (M, 3) of each foot point's contacts in each time bin, and which are
    heels (M,): a foot resting in one place for a second is one sample of the floor, its
    depth error shared by all its frames, not sixty independent ones."""
    f, j = np.nonzero(contacts)
    key = (f // frames_per_bin) * len(FOOT_POINTS) + j
    uniq, inv = np.unique(key, return_inverse=True)
    sums = np.zeros((len(uniq), 3))
    np.add.at(sums, inv, feet[f, j])
    counts = np.bincount(inv, minlength=len(uniq))[:, None]
    kinds = np.array([p in _HEELS for p in FOOT_POINTS])[uniq % len(FOOT_POINTS)]
    return sums / counts, kinds


def _fit(feet: FloatArray, speed: FloatArray, n0: FloatArray, sigma: float, fps: float,
         s: FloorSettings) -> tuple[FloatArray, float, npt.NDArray[np.bool_], float]:
    """Steps 2-3 on foot points (F, 4, 3): normal, offset, contacts (F, 4), tilt sigma."""
    finite = np.isfinite(feet).all(-1)
    slow = finite & (speed < s.max_speed_m_s)
    n, d, sd = n0, 0.0, sigma
    contacts = np.zeros(finite.shape, dtype=bool)
    per_bin = max(1, round(s.bin_s * fps))
    for k in range(s.passes):
        h = np.where(finite, np.nan_to_num(feet) @ n + d, np.nan)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # frames without feet
            lowest = np.nanmin(h, axis=1, keepdims=True)
        # a frame's lowest foot rests (someone standing, walking or sitting has a foot on
        # the floor): chosen per frame, so a wrong start tilt cannot hide far-away contacts
        contacts = slow & (h < lowest + s.foot_band_m)
        if k > 0:  # and, once there is a floor, near it
            contacts &= np.abs(h) < s.contact_band_m
        if contacts.sum() < s.min_contacts:
            raise FloorError(f"{int(contacts.sum())} foot contacts found, at least "
                             f"{s.min_contacts} needed (feet not seen resting)")
        pts, heel = _binned(feet, contacts, per_bin)
        n, d, sd = _plane(pts, heel, n0, sigma, s.contact_band_m / 2, s.depth_sigma_m)
    return n, d, contacts, sd


def fit_floor(points: npt.ArrayLike, fps: float, settings: FloorSettings | None = None,
              visibility: npt.ArrayLike | None = None) -> Floor:
    """The floor of a take in the camera frame (module docstring).

    Parameters
    ----------
    points : array of shape (F, 33, 3)
        Camera-frame landmarks (metres), NaN where missing.
    fps : float
        Frame rate (for the contacts' speeds).
    settings : FloorSettings, optional
    visibility : array of shape (F, 33), optional
        MediaPipe's visibility: foot landmarks below ``min_visibility`` are not contacts
        (a foot hidden behind a desk is guessed, not seen).

    Returns
    -------
    Floor

    Raises
    ------
    FloorError
        Too few contacts, contacts that do not lie on a plane, or a floor below which the
        camera would stand.
    """
    s = settings or FloorSettings()
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 3 or p.shape[1:] != (len(Landmark), 3):
        raise ValueError(f"points must have shape (F, {len(Landmark)}, 3), got {p.shape}")
    if not fps > 0:
        raise UsageError(f"fps must be positive, got {fps}")
    n0, sigma, prior = up_prior(p, s)
    feet = p[:, [int(j) for j in FOOT_POINTS]]
    if visibility is not None:
        seen = np.asarray(visibility, dtype=np.float64)[:, [int(j) for j in FOOT_POINTS]]
        feet = np.where((seen >= s.min_visibility)[..., None], feet, np.nan)
    speed = _speeds(feet, fps)
    n, d, contacts, tilt_sd = _fit(feet, speed, n0, sigma, fps, s)
    h = feet[contacts] @ n + d
    rms = robust_sd(h)
    if rms > s.max_rms_m:
        raise FloorError(f"the foot contacts do not lie on one plane (height spread "
                         f"{100 * rms:.0f} cm, at most {100 * s.max_rms_m:.0f} cm expected)")
    if d <= 0:
        raise FloorError("the fitted floor passes above the camera")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # frames without feet
        drift = _drift(feet, n, d)
    tilt = math.degrees(math.acos(float(np.clip(n @ n0, -1.0, 1.0))))
    return Floor(n, d, contacts, rms, prior, tilt, drift, math.degrees(tilt_sd))


def _drift(feet: FloatArray, n: FloatArray, d: float) -> float | None:
    """Step 4: how far (metres) the lowest foot of the first or the last third of the take
    stands, in the median, from the whole take's: on a fixed camera's floor a foot always
    rests or swings a little above it; when the camera tilts, the floor it sees tilts, by
    the tilt times the feet's distance (20 degrees at 4 m: 1.4 m). None with too few frames
    where a foot is seen."""
    low = np.nanmin(np.where(np.isfinite(feet).all(-1), feet @ n + d, np.nan), axis=1) \
        if np.isfinite(feet).any() else np.full(feet.shape[0], np.nan)
    seen = np.isfinite(low)
    F = feet.shape[0]
    thirds = (seen & (np.arange(F) < F // 3), seen & (np.arange(F) >= F - F // 3))
    if min(t.sum() for t in thirds) < 5:
        return None
    whole = float(np.median(low[seen]))
    return max(abs(float(np.median(low[t])) - whole) for t in thirds)


def camera_moved(floor: Floor, settings: FloorSettings | None = None) -> str | None:
    """A warning when the floor does not look like one floor under a still camera, else
    None: the feet of the first or last third of the take stand off it (`Floor.drift_m`
    over ``max_drift_m``), or it tilts from the body's vertical by more than
    ``max_tilt_deg`` (a camera that tilts while the person walks on makes the contacts of
    the two ends of the walk lie on two planes, which one plane fits only tilted). A camera
    that only pans about the vertical keeps the floor where it was in its frame: that
    motion is not seen here."""
    s = settings or FloorSettings()
    if floor.drift_m is not None and floor.drift_m > s.max_drift_m:
        why = (f"the feet of the first or last third of the take stand "
               f"{100 * floor.drift_m:.0f} cm off the floor")
    elif floor.tilt_from_prior_deg > s.max_tilt_deg:
        why = (f"the floor fitted to the feet tilts {floor.tilt_from_prior_deg:.0f} deg from "
               "the body's vertical")
    else:
        return None
    return (f"the floor seen by the camera is not one still floor ({why}): the camera "
            "probably moved (or the floor is not flat); positions in the room are unreliable")


def floor_uncertain(floor: Floor, settings: FloorSettings | None = None) -> str | None:
    """A warning when the floor's normal is uncertain by more than ``max_tilt_sd_deg`` (one
    sigma, `Floor.tilt_sd_deg`), else None. On the pose2sim demo (a person balancing in
    one place for 1.7 s) each camera's floor is uncertain by 7.7-15 degrees and 4-31 degrees
    off the calibration's; on the office clip (walking in, sitting, walking out) by 2.2
    degrees; a synthetic 6 s walk, or a short walk and 3 s sitting, 4.2-4.5 degrees. The
    figure errs small where the feet's depths err together (one view's depth of two feet
    side by side is not independent, as the solve takes it): cam01's floor is 31 degrees
    off with 8.8 of sigma. Merging a foot's time bins that rest in one place changes it
    by under 1 degree there."""
    s = settings or FloorSettings()
    if not floor.tilt_sd_deg > s.max_tilt_sd_deg:
        return None
    return (f"the floor is uncertain by {floor.tilt_sd_deg:.0f} deg (one sigma; the feet were "
            "seen resting in too few places to tilt a plane): the vertical, heights over the "
            "floor and the trunk's inclination may be off by that much or more")


def room_frame(floor: Floor) -> RoomFrame:
    """The room frame on ``floor`` (module docstring)."""
    z = floor.normal
    view = np.array([0.0, 0.0, 1.0])
    x = view - (view @ z) * z
    if np.linalg.norm(x) < 1e-6:  # looking straight down: the image's up is forward
        image_up = np.array([0.0, -1.0, 0.0])
        x = image_up - (image_up @ z) * z
    x = _unit(x)
    y = np.cross(z, x)
    return RoomFrame(np.stack([x, y, z]), -floor.offset_m * z)
