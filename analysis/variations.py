"""Variations of labelled TUG recordings: the ways real recordings differ from the dev set.

Each function takes a `Labelled` recording (3D points, per-frame phase labels, time stamps)
and returns a changed copy whose labels still say what the person does in every frame, so
a segmentation can be scored on it as on the original (`scripts/evaluate_tug.py
--families`). The changes are those seen on recordings the method had never met:

* the sensor tilted (`rotated`: pitch about its lateral axis, roll about its viewing axis);
* a patient faster or slower (`retimed` by a speed factor), or slower in one movement only
  (`phases_retimed`), and another frame rate (`resampled`);
* a standing stop of any length (`with_stop`: the person slows to a halt over
  ``ramp_s``, stands swaying slightly, and goes on; the stop is labelled as the phase it
  interrupts, as a clinician would score it: a stop before the turn belongs to the walk);
* a smaller or larger person on the same walkway (`resized`);
* tracking noise, frame to frame (`with_noise`) or wandering over a fraction of a second
  (`with_drift`, as a pose model's landmark does), left and right swapped for moments
  (`with_swaps`), dropped frames (`with_drops`: rows removed, time stamps kept), a second
  of lost tracking (`with_gap`) and a recording that starts late (`cut`);
* the product's own inputs: the recording seen by one camera (`seen_by_one_camera`) or a
  calibrated pair (`seen_by_two_cameras`) at the sensor's place, a pose model's landmarks
  made from it with errors of a measured size (`monocular.simulate`) and taken through
  ``iaso process``'s single-camera or offline path;
* several of these at once (`FAMILIES`' combined entries), as a real recording has them.

Numpy, but for the camera families, which run those paths. Time warps interpolate the
joints linearly between the two source frames around each new instant (NaN when either is
missing) and take the label of the nearest source frame.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from analysis.evaluation import boundary_frames
from analysis.segmentation import PHASE_CODE
from analysis.signals import HIPS, midpoint
from iaso.skeleton import MIRROR_PERMUTATION, Landmark
from monocular.simulate import wandering

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


@dataclass(frozen=True)
class Labelled:
    """A labelled recording.

    Attributes
    ----------
    points : ndarray of shape (N, 33, 3), metres, NaN where missing.
    labels : ndarray of shape (N,), phase codes 0-5 (`analysis.segmentation.PHASES`).
    time_s : ndarray of shape (N,), capture time of each frame, increasing.
    fps : nominal frame rate.
    name : what the recording is (for tables and messages).
    """

    points: FloatArray
    labels: IntArray
    time_s: FloatArray
    fps: float
    name: str = ""

    def __post_init__(self) -> None:
        n = len(self.points)
        if self.points.shape[1:] != (33, 3) or self.labels.shape != (n,) or \
                self.time_s.shape != (n,):
            raise ValueError(f"points (N, 33, 3), labels (N,) and time_s (N,) required; got "
                             f"{self.points.shape}, {self.labels.shape}, {self.time_s.shape}")

    @classmethod
    def regular(cls, points: npt.ArrayLike, labels: npt.ArrayLike, fps: float,
                name: str = "") -> Labelled:
        """A recording sampled at ``fps`` from time 0."""
        p = np.asarray(points, dtype=float)
        return cls(p, np.asarray(labels, dtype=np.int64), np.arange(len(p)) / fps, fps, name)

    def boundary_s(self, name: str) -> float:
        """Time of the first frame after a labelled boundary (see
        `analysis.evaluation.boundary_frames`); `KeyError` when the labels lack it."""
        return float(self.time_s[boundary_frames(self.labels)[name]])


def rotated(rec: Labelled, axis: npt.ArrayLike, angle_deg: float) -> Labelled:
    """The recording seen by a sensor turned by ``angle_deg`` about ``axis`` (3,) through
    its origin (Rodrigues' formula; positive angles counter-clockwise about the axis)."""
    k = np.asarray(axis, dtype=float)
    k = k / np.linalg.norm(k)
    a = np.radians(angle_deg)
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    r = np.eye(3) + np.sin(a) * kx + (1.0 - np.cos(a)) * (kx @ kx)
    return replace(rec, points=rec.points @ r.T, name=f"{rec.name} rotated {angle_deg:+g} deg")


def warped(rec: Labelled, t_new: FloatArray, t_src: FloatArray, name: str) -> Labelled:
    """A recording sampled at times ``t_new`` (M,) showing the source at ``t_src`` (M,).

    Joints are interpolated linearly between the two source frames around each ``t_src``
    (NaN when either is missing); labels are those of the nearest source frame.
    """
    ts = rec.time_s
    t_src = np.clip(np.asarray(t_src, dtype=float), ts[0], ts[-1])
    hi = np.clip(np.searchsorted(ts, t_src, side="right"), 1, len(ts) - 1)
    lo = hi - 1
    span = ts[hi] - ts[lo]
    w = np.where(span > 0, (t_src - ts[lo]) / np.where(span > 0, span, 1.0), 0.0)
    pts = (1.0 - w)[:, None, None] * rec.points[lo] + w[:, None, None] * rec.points[hi]
    nearest = np.where(w < 0.5, lo, hi)
    return Labelled(pts, rec.labels[nearest].copy(), np.asarray(t_new, dtype=float), rec.fps,
                    name)


def retimed(rec: Labelled, speed: float) -> Labelled:
    """The whole trial performed ``speed`` times as fast (0.5: a patient twice as slow),
    recorded at the same frame rate."""
    duration = rec.time_s[-1] - rec.time_s[0]
    t_new = np.arange(0.0, duration / speed + 1e-9, 1.0 / rec.fps)
    return warped(rec, t_new, rec.time_s[0] + t_new * speed, f"{rec.name} at {speed:g}x speed")


def phases_retimed(rec: Labelled, speeds: dict[str, float]) -> Labelled:
    """The labelled phases named in ``speeds`` (`analysis.segmentation.PHASES`) performed
    that many times as fast (0.4: a rise two and a half times as slow), the rest as
    recorded, at the same frame rate; the labels stretch with their phases."""
    factor = np.ones(len(rec.labels))
    for name, speed in speeds.items():
        factor[rec.labels == PHASE_CODE[name]] = speed
    t_new_of_src = np.concatenate([[0.0], np.cumsum(np.diff(rec.time_s) / factor[:-1])])
    t_new = np.arange(0.0, t_new_of_src[-1] + 1e-9, 1.0 / rec.fps)
    t_src = np.interp(t_new, t_new_of_src, rec.time_s)
    what = ", ".join(f"{k} {v:g}x" for k, v in speeds.items())
    return warped(rec, t_new, t_src, f"{rec.name} with {what}")


def resampled(rec: Labelled, fps: float) -> Labelled:
    """The recording at another frame rate (linear interpolation of the joints)."""
    duration = rec.time_s[-1] - rec.time_s[0]
    t_new = np.arange(0.0, duration + 1e-9, 1.0 / fps)
    out = warped(rec, t_new, rec.time_s[0] + t_new, f"{rec.name} at {fps:g} fps")
    return replace(out, fps=fps)


def _ramp(u: FloatArray) -> FloatArray:
    """Smooth step 0 -> 1 over u in [0, 1]."""
    u = np.clip(u, 0.0, 1.0)
    return (1.0 - np.cos(np.pi * u)) / 2.0


def with_stop(rec: Labelled, at_s: float, stop_s: float, ramp_s: float = 0.5,
              sway_m: float = 0.005, seed: int = 0) -> Labelled:
    """A standing stop of ``stop_s`` seconds inserted at source time ``at_s``.

    The person slows to a halt over the ``ramp_s`` before ``at_s`` (the source plays ever
    slower), stands still for ``stop_s`` with a slow sway of about ``sway_m`` of the whole
    body and per-joint jitter of the same size, then speeds up again over ``ramp_s``. The
    frames of the stop carry the label at ``at_s``.
    """
    dt = 1.0 / rec.fps
    extra = stop_s + ramp_s  # the two half-speed ramps cost ramp_s of source time in all
    duration = rec.time_s[-1] - rec.time_s[0] + extra
    t_new = np.arange(0.0, duration + 1e-9, dt)
    t0 = at_s - rec.time_s[0]
    # source speed: 1, down to 0 over the ramp ending at the stop, 0, back up to 1
    down = t0 - ramp_s / 2  # the ramp-down starts here (new time); it covers ramp_s / 2 of source
    speed = np.ones_like(t_new)
    speed -= _ramp((t_new - down) / ramp_s)
    speed += _ramp((t_new - (down + ramp_s + stop_s)) / ramp_s)
    t_src = rec.time_s[0] + np.concatenate([[0.0], np.cumsum((speed[1:] + speed[:-1]) / 2 * dt)])
    out = warped(rec, t_new, t_src, f"{rec.name} with a {stop_s:g} s stop at {at_s:.2f} s")
    rng = np.random.default_rng(seed)
    still = 1.0 - speed  # 1 while stopped, blending in and out with the ramps
    n = len(t_new)
    sway = np.cumsum(rng.normal(0.0, 1.0, (n, 3)), axis=0)
    k = max(1, round(rec.fps))
    sway = np.apply_along_axis(lambda x: np.convolve(x, np.ones(k) / k, mode="same"), 0, sway)
    sway -= sway.mean(axis=0)
    sway *= sway_m / max(float(sway.std()), 1e-12)
    jitter = rng.normal(0.0, sway_m, out.points.shape)
    pts = out.points + still[:, None, None] * (sway[:, None, :] + jitter)
    return replace(out, points=pts)


def resized(rec: Labelled, factor: float, up: npt.ArrayLike = (0.0, 1.0, 0.0)) -> Labelled:
    """The same walk by a person ``factor`` times the size on the same walkway: every
    frame's body scaled about the floor point below its pelvis, so heights, limbs and the
    rise scale and the pelvis's path over the floor stays (a stance foot then slides by
    ``1 - factor`` of the pelvis's speed). The floor is the ankles' lowest decile along
    ``up`` (the sensor's up axis, a Kinect's +y by default)."""
    p = rec.points
    u = np.asarray(up, dtype=float) / np.linalg.norm(up)
    floor = float(np.nanpercentile(p[:, [Landmark.LEFT_ANKLE, Landmark.RIGHT_ANKLE]] @ u, 10))
    pelvis = midpoint(p, HIPS)
    centre = pelvis - ((pelvis @ u) - floor)[:, None] * u
    pts = centre[:, None, :] + factor * (p - centre[:, None, :])
    return replace(rec, points=pts, name=f"{rec.name} by a person {factor:g}x the size")


def with_gap(rec: Labelled, at_s: float, gap_s: float) -> Labelled:
    """The person not tracked for ``gap_s`` seconds centred on ``at_s``: the rows are kept,
    with every landmark NaN (as a recording writes lost tracking)."""
    pts = rec.points.copy()
    pts[np.abs(rec.time_s - at_s) < gap_s / 2] = np.nan
    return replace(rec, points=pts, name=f"{rec.name} untracked {gap_s:g} s at {at_s:.2f} s")


def with_swaps(rec: Labelled, count: int, swap_s: float, seed: int = 0) -> Labelled:
    """Left and right swapped ``count`` times, for ``swap_s`` seconds each at random
    instants (every left landmark given its right twin's position and the other way round),
    as a tracker that confuses the sides of a person seen from behind does."""
    rng = np.random.default_rng(seed)
    pts = rec.points.copy()
    for t0 in rng.uniform(rec.time_s[0], rec.time_s[-1] - swap_s, count):
        inside = (rec.time_s >= t0) & (rec.time_s < t0 + swap_s)
        pts[inside] = pts[inside][:, list(MIRROR_PERMUTATION)]
    return replace(rec, points=pts, name=f"{rec.name} with {count} left/right swaps")


def with_noise(rec: Labelled, sd_m: float, seed: int = 0) -> Labelled:
    """Independent Gaussian noise of ``sd_m`` on every coordinate of every joint."""
    rng = np.random.default_rng(seed)
    return replace(rec, points=rec.points + rng.normal(0.0, sd_m, rec.points.shape),
                   name=f"{rec.name} with {100 * sd_m:g} cm noise")


def with_drift(rec: Labelled, sd_m: float, corr_s: float, seed: int = 0) -> Labelled:
    """Noise that wanders: independent Gaussian noise on every coordinate of every joint,
    smoothed over ``corr_s`` seconds (a Gaussian kernel of that standard deviation) and
    scaled to ``sd_m``. A pose model's landmark errs like this, sliding over the body for a
    fraction of a second, where a depth sensor's noise changes from frame to frame
    (`with_noise`); a derivative window no longer averages it out."""
    d = wandering(np.random.default_rng(seed), rec.points.shape, sd_m, corr_s * rec.fps)
    return replace(rec, points=rec.points + d,
                   name=f"{rec.name} with {100 * sd_m:g} cm of drift over {corr_s:g} s")


#: The simulated camera of `seen_by_one_camera`: 1920 x 1080 pixels, 1100 px focal length
#: (82 deg across), no lens distortion; its intrinsics known, as after ``iaso calibrate
#: intrinsics``.
SIM_SIZE = (1920, 1080)
SIM_FOCAL_PX = 1100.0
#: Sensor frame (y up, z along the view, x to its left, as the dev Kinect trials') ->
#: camera frame (x right, y down, z along the view): a half turn about the view.
_SENSOR_TO_CAMERA = np.diag([-1.0, -1.0, 1.0])
#: Room frame of a single-camera take (x the view along the floor, y left, z up) -> the
#: sensor's axes (x left, y up, z along the view).
_ROOM_TO_SENSOR = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])


def seen_by_one_camera(rec: Labelled, depth_sd_m: float, pixel_sd: float, corr_s: float,
                       seed: int = 0) -> Labelled:
    """The recording as one camera at the sensor's place would give it: a pose model's 2D
    and world landmarks with errors of ``pixel_sd`` pixels and ``depth_sd_m`` of relative
    depth, wandering over ``corr_s`` seconds (`monocular.simulate.pose_model_view`), taken
    through the single-camera path of ``iaso process`` (`monocular.take.process_monocular`:
    placement, skeleton fit, floor, room frame, low-pass), and put back in the sensor's axes
    (y up) from the room frame it found. The recording's frame must be a sensor's (y up, z
    along its view), as the dev Kinect trials' are. Landmarks the recording lacks (a
    Kinect's face and heels) are unseen."""
    from iaso.rig import Camera
    from monocular.camera import MonoCamera
    from monocular.simulate import pose_model_view
    from monocular.take import process_monocular

    K = _sim_matrix()
    kp, world = pose_model_view(rec.points @ _SENSOR_TO_CAMERA, K, depth_sd_m=depth_sd_m,
                                pixel_sd=pixel_sd, corr_frames=corr_s * rec.fps, seed=seed)
    camera = MonoCamera(Camera("simulated", SIM_SIZE, K), "simulated camera", assumed=False)
    res = process_monocular(kp, world, camera, rec.fps, where=rec.name or "recording")
    pts = res.points @ _ROOM_TO_SENSOR.T if res.room is not None \
        else res.points @ _SENSOR_TO_CAMERA
    return replace(rec, points=pts, name=f"{rec.name} seen by one camera")


def _sim_matrix() -> FloatArray:
    return np.array([[SIM_FOCAL_PX, 0.0, SIM_SIZE[0] / 2], [0.0, SIM_FOCAL_PX, SIM_SIZE[1] / 2],
                     [0.0, 0.0, 1.0]])


#: Where the two simulated cameras of `seen_by_two_cameras` look: a point this far along the
#: sensor's view (the far end of a 3 m walkway seen from 1 m behind the chair).
SIM_CONVERGE_M = 4.0


def two_camera_rig(baseline_m: float):
    """Two of the simulated cameras (`SIM_SIZE`, `SIM_FOCAL_PX`) at the sensor's place,
    ``baseline_m`` apart across its view, each turned in to look at the point
    `SIM_CONVERGE_M` along it; world frame: the sensor's (y up)."""
    from scipy.spatial.transform import Rotation

    from iaso.rig import Camera, Rig

    cams = []
    for k, x in enumerate((-baseline_m / 2, baseline_m / 2)):
        R = Rotation.from_euler("y", -np.arctan2(x, SIM_CONVERGE_M)).as_matrix() \
            @ _SENSOR_TO_CAMERA
        cams.append(Camera(f"cam{k}", SIM_SIZE, _sim_matrix(), np.zeros(5),
                           Rotation.from_matrix(R).as_rotvec(), -R @ np.array([x, 0.0, 0.0])))
    return Rig(cams, "sensor", "+y")


def seen_by_two_cameras(rec: Labelled, baseline_m: float, depth_sd_m: float, pixel_sd: float,
                        corr_s: float, seed: int = 0) -> Labelled:
    """The recording as a calibrated pair at the sensor's place would give it
    (`two_camera_rig`): each camera's pose-model landmarks with the errors of
    `seen_by_one_camera`, independent between the cameras, triangulated by ``iaso
    process``'s offline path (`triangulation.offline.process_offline`: robust triangulation,
    relabelling, gap filling, low-pass), in the sensor's frame."""
    from monocular.simulate import pose_model_view
    from triangulation.offline import process_offline

    rig = two_camera_rig(baseline_m)
    kps, worlds = [], []
    for k, cam in enumerate(rig.cameras):
        kp, world = pose_model_view(rec.points @ cam.rotation_matrix.T + cam.translation,
                                    cam.matrix, depth_sd_m=depth_sd_m, pixel_sd=pixel_sd,
                                    corr_frames=corr_s * rec.fps, seed=2 * seed + k)
        kps.append(kp)
        worlds.append(world)
    res = process_offline(rig, np.stack(kps), np.stack(worlds), rec.fps)
    return replace(rec, points=res.points, name=f"{rec.name} seen by two cameras")


def with_drops(rec: Labelled, fraction: float, seed: int = 0) -> Labelled:
    """A random ``fraction`` of the frames removed (the rows are gone, the time stamps of
    the others kept, as in a session whose camera dropped frames); first and last kept."""
    rng = np.random.default_rng(seed)
    n = len(rec.labels)
    keep = rng.random(n) >= fraction
    keep[0] = keep[-1] = True
    return Labelled(rec.points[keep], rec.labels[keep], rec.time_s[keep], rec.fps,
                    f"{rec.name} with {100 * fraction:g} % of frames dropped")


def cut(rec: Labelled, start_s: float) -> Labelled:
    """The recording from ``start_s`` on (a camera started late)."""
    keep = rec.time_s >= start_s - 1e-9
    return Labelled(rec.points[keep], rec.labels[keep], rec.time_s[keep] - start_s, rec.fps,
                    f"{rec.name} from {start_s:.2f} s")


def slow_with_stop(rec: Labelled, speed: float, stop_s: float, seated_s: float,
                   seed: int = 0) -> Labelled:
    """The whole trial ``speed`` times as fast with a standing stop of ``stop_s`` before the
    turn, recorded from ``seated_s`` before the labelled start (a camera started just
    before the patient rose; ``np.inf``: from the first frame)."""
    slow = retimed(rec, speed)
    slow = with_stop(slow, _before_turn(slow), stop_s, seed=seed)
    return cut(slow, max(0.0, slow.boundary_s("start") - seated_s))


def _mid(rec: Labelled, a: str, b: str) -> float:
    return (rec.boundary_s(a) + rec.boundary_s(b)) / 2


def _before_turn(rec: Labelled) -> float:
    """The last walk-out instant before the labelled turn."""
    return rec.boundary_s("turn_start") - 1.0 / rec.fps


def _sitting_down_at(rec: Labelled, up: float) -> float:
    """The last instant of the turn to sit with the pelvis still the fraction ``up`` of the
    way from the seat to its walking height: 0.95 the person stands in front of the chair,
    about to sit, 0.5 half way down. The vertical is the walks' median shoulders-over-ankles
    direction."""
    p = rec.points
    mid = (p[:, Landmark.LEFT_HIP] + p[:, Landmark.RIGHT_HIP]) / 2
    walk = np.isin(rec.labels, [PHASE_CODE["walk_out"], PHASE_CODE["walk_back"]])
    axis = np.nanmedian((p[walk][:, [Landmark.LEFT_SHOULDER, Landmark.RIGHT_SHOULDER]].mean(1)
                         - p[walk][:, [Landmark.LEFT_ANKLE, Landmark.RIGHT_ANKLE]].mean(1)),
                        axis=0)
    h = mid @ (axis / np.linalg.norm(axis))
    approach, seated = rec.boundary_s("approach"), rec.boundary_s("seated")
    stand = np.nanmedian(h[walk])
    seat = np.nanmedian(h[rec.time_s >= seated])
    high = np.flatnonzero((rec.time_s >= approach) & (rec.time_s < seated)
                          & (h >= seat + up * (stand - seat)))
    return float(rec.time_s[high[-1]]) if len(high) else approach


#: Sensor axes of a Kinect (x lateral, y up, z depth along the walkway).
LATERAL, DEPTH = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])

#: The robustness families of ``scripts/evaluate_tug.py --families``: name to the change
#: made to a dev trial (recorded by a Kinect looking along the walkway). ``seed`` varies the
#: random parts per trial.
ONE_CAMERA = "one camera, pose model's errors"
TWO_CAMERAS = "two cameras 0.5 m apart, same errors"
PATIENT = "1/3x, 6.5 s stop, drift, 60 fps"
PATIENT_TWO_CAMERAS = "1/3x, 6.5 s stop, two cameras"
FAMILIES: dict[str, Callable[[Labelled, int], Labelled]] = {
    "unchanged": lambda r, s: r,
    "pitched +10 deg": lambda r, s: rotated(r, LATERAL, 10.0),
    "pitched -10 deg": lambda r, s: rotated(r, LATERAL, -10.0),
    "rolled +10 deg": lambda r, s: rotated(r, DEPTH, 10.0),
    "rolled -10 deg": lambda r, s: rotated(r, DEPTH, -10.0),
    "2 s stop before the turn": lambda r, s: with_stop(r, _before_turn(r), 2.0, seed=s),
    "10 s stop before the turn": lambda r, s: with_stop(r, _before_turn(r), 10.0, seed=s),
    "5 s stop mid-walk out": lambda r, s: with_stop(r, _mid(r, "standing", "turn_start"), 5.0,
                                                   seed=s),
    "5 s stop mid-walk back": lambda r, s: with_stop(r, _mid(r, "turn_end", "approach"), 5.0,
                                                    seed=s),
    "5 s stop before sitting": lambda r, s: with_stop(r, _sitting_down_at(r, 0.95), 5.0,
                                                     seed=s),
    "3 s hold half way down": lambda r, s: with_stop(r, _sitting_down_at(r, 0.5), 3.0,
                                                    seed=s),
    "3 s freeze mid-turn": lambda r, s: with_stop(r, _mid(r, "turn_start", "turn_end"), 3.0,
                                                  seed=s),
    "0.5x speed": lambda r, s: retimed(r, 0.5),
    "0.25x speed": lambda r, s: retimed(r, 0.25),
    "2x speed": lambda r, s: retimed(r, 2.0),
    # one movement slow, the rest not (a patient slow to rise, to sit or to turn)
    "rise 0.4x as fast": lambda r, s: phases_retimed(r, {"sit_to_stand": 0.4}),
    "sitting down 0.4x as fast": lambda r, s: phases_retimed(r, {"turn_to_sit": 0.4}),
    "turn 0.4x as fast": lambda r, s: phases_retimed(r, {"turn": 0.4}),
    "walks 0.5x as fast": lambda r, s: phases_retimed(r, {"walk_out": 0.5, "walk_back": 0.5}),
    "60 fps": lambda r, s: resampled(r, 60.0),
    "15 fps": lambda r, s: resampled(r, 15.0),
    "person 0.8x the size": lambda r, s: resized(r, 0.8),
    "person 1.2x the size": lambda r, s: resized(r, 1.2),
    "2 cm noise": lambda r, s: with_noise(r, 0.02, seed=s),
    "2 cm drift over 0.3 s": lambda r, s: with_drift(r, 0.02, 0.3, seed=s),
    "5 left/right swaps of 0.3 s": lambda r, s: with_swaps(r, 5, 0.3, seed=s),
    "10 % frames dropped": lambda r, s: with_drops(r, 0.10, seed=s),
    "1 s untracked mid-walk out": lambda r, s: with_gap(r, _mid(r, "standing", "turn_start"),
                                                        1.0),
    "1 s untracked mid-turn": lambda r, s: with_gap(r, _mid(r, "turn_start", "turn_end"), 1.0),
    "1 s untracked mid-rise": lambda r, s: with_gap(r, _mid(r, "start", "standing"), 1.0),
    "1 s untracked mid-turn to sit": lambda r, s: with_gap(r, _mid(r, "approach", "seated"),
                                                           1.0),
    "starts mid-rise": lambda r, s: cut(r, _mid(r, "start", "standing")),
    # the product's own input: one camera where the sensor was, a pose model's errors of the
    # size measured on the pose2sim demo (`monocular.simulate`), the single-camera path
    ONE_CAMERA: lambda r, s: seen_by_one_camera(r, 0.08, 3.0, 0.2, seed=s),
    # the robot's default: a calibrated pair, each camera with those errors, triangulated
    TWO_CAMERAS: lambda r, s: seen_by_two_cameras(r, 0.5, 0.08, 3.0, 0.2, seed=s),
    # several at once, as in a real recording: the Parkinson's patient (slow, a long
    # stop before the turn) seen through noisier landmarks, and a long stop in heavy noise
    "0.5x, 6 s stop, 1 cm noise": lambda r, s: with_noise(
        slow_with_stop(r, 0.5, 6.0, np.inf, seed=s), 0.01, seed=s),
    "10 s stop, 2 cm noise": lambda r, s: with_noise(
        with_stop(r, _before_turn(r), 10.0, seed=s), 0.02, seed=s),
    # the patient as a pose model at 60 fps gives them: three times as slow (a
    # 30-40 s TUG), a 6.5 s stop before the turn, under a second of sitting recorded before
    # the rise, landmarks wandering by 1 cm over 0.3 s
    PATIENT: lambda r, s: resampled(with_drift(slow_with_stop(r, 1 / 3, 6.5, 0.8, seed=s),
                                               0.01, 0.3, seed=s), 60.0),
    # the same patient seen by the robot's default pair (`TWO_CAMERAS`' errors)
    PATIENT_TWO_CAMERAS: lambda r, s: resampled(seen_by_two_cameras(
        slow_with_stop(r, 1 / 3, 6.5, 0.8, seed=s), 0.5, 0.08, 3.0, 0.2, seed=s), 60.0),
}
#: How many times faster than the dev trial each family plays (1 where not listed): its
#: transition errors in the trial's own time are the seconds times this.
SPEEDS: dict[str, float] = {"0.5x speed": 0.5, "0.25x speed": 0.25, "2x speed": 2.0,
                            "0.5x, 6 s stop, 1 cm noise": 0.5, PATIENT: 1 / 3,
                            PATIENT_TWO_CAMERAS: 1 / 3}
