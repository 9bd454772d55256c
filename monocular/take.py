"""A single-camera take in 3D (offline, ``iaso process``): the body placed in the camera's
frame, the skeleton fitted, the floor found and everything expressed in the room frame.

Steps: `monocular.labels` (left and right put back where MediaPipe took the person's front
for their back), `monocular.placement` (each frame's world landmarks placed where the camera
sees them), `monocular.floor` on the placed body (which contacts rest on the floor), the skeleton
fit (`monocular.skeleton_fit`) with those feet held on that floor, the floor fitted again on
the fitted feet, then the room frame, short gaps filled and a zero-phase low-pass. What one
camera cannot know is said: where no floor is found (feet never seen resting) the result
stays in the camera's frame, and a floor that moves during the take (the camera moved) is a
warning; both go to ``session.json``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from iaso.errors import InputFileError, UsageError
from iaso.skeleton import LIMB_JOINTS, Landmark
from monocular.camera import MonoCamera, project
from monocular.floor import (
    FOOT_POINTS,
    Floor,
    FloorError,
    FloorSettings,
    RoomFrame,
    camera_moved,
    fit_floor,
    floor_uncertain,
    room_frame,
)
from monocular.labels import mirror, mirrored_frames
from monocular.placement import Placement, place_body
from monocular.skeleton_fit import Contacts, FitSettings, fit_skeleton, take_bone_lengths
from monocular.stature import check_height, height_scale
from triangulation.filters import butterworth_zero_phase
from triangulation.gaps import fill_gaps

FloatArray = npt.NDArray[np.float64]

CAMERA_UP_AXIS = "-y"
ROOM_UP_AXIS = "+z"


class MonocularError(InputFileError):
    """Nothing usable can be made of a single-camera take (no frame shows enough of the
    person to place it)."""


@dataclass(frozen=True)
class MonocularSettings:
    """Typed settings of `process_monocular`.

    fit : the skeleton fit's settings; None keeps the placed world landmarks (the fit off).
    floor : the floor fit's settings.
    root_cutoff_hz : low-pass (zero-phase) of the placement's pelvis distance, which holds
        the fit's scale (the placement jitters from frame to frame).
    cutoff_hz : final low-pass of the trajectories (None: none); max_gap_s : gaps filled.
    subject_height_m : the person's measured height: MediaPipe's average-sized skeleton is
        scaled to it (`monocular.stature`), so depth, distances and speeds follow the person;
        None keeps MediaPipe's size.
    """

    fit: FitSettings | None = field(default_factory=FitSettings)
    floor: FloorSettings = field(default_factory=FloorSettings)
    root_cutoff_hz: float = 2.0
    cutoff_hz: float | None = 6.0
    max_gap_s: float = 0.2
    subject_height_m: float | None = None

    def __post_init__(self) -> None:
        if self.subject_height_m is not None:
            check_height(self.subject_height_m, "monocular: subject_height_m")
        if not self.root_cutoff_hz > 0 or not self.max_gap_s >= 0 or (
                self.cutoff_hz is not None and not self.cutoff_hz > 0):
            raise UsageError(f"monocular: root_cutoff_hz and cutoff_hz must be positive and "
                             f"max_gap_s >= 0, got {self.root_cutoff_hz}, {self.cutoff_hz}, "
                             f"{self.max_gap_s}")


@dataclass(frozen=True)
class MonocularResult:
    """A single-camera take in 3D.

    points : ndarray of shape (F, 33, 3)
        Final landmarks (metres) in the room frame, or the camera frame without a floor.
    raw : ndarray of shape (F, 33, 3)
        The same before gap filling and smoothing.
    camera_points : ndarray of shape (F, 33, 3)
        The fitted landmarks in the camera frame (x right, y down, z forward).
    placement : Placement
    floor : Floor or None; room : RoomFrame or None
    world_frame, up_axis : what ``session.json`` records.
    reprojection_px : ndarray of shape (F, 33): the fitted landmarks against the 2D ones.
    lengths_m : ndarray of shape (B,): the take's bone lengths (`skeleton_fit.FIT_BONES`).
    camera : the intrinsics used.
    relabelled : ndarray of shape (F,), bool: frames whose left and right MediaPipe had
        exchanged (`monocular.labels`), put back.
    warnings : what the result cannot be trusted for, one sentence each.
    height_scale : the factor MediaPipe's skeleton was scaled by to the person's height
        (None: not scaled).
    """

    points: FloatArray
    raw: FloatArray
    camera_points: FloatArray
    placement: Placement
    floor: Floor | None
    room: RoomFrame | None
    world_frame: str
    up_axis: str
    reprojection_px: FloatArray
    lengths_m: FloatArray
    camera: MonoCamera
    relabelled: npt.NDArray[np.bool_]
    warnings: tuple[str, ...] = ()
    height_scale: float | None = None

    def summary(self) -> dict:
        """JSON-ready figures for ``session.json`` (``quality.monocular``)."""
        limb = [int(j) for j in LIMB_JOINTS]
        rep = self.reprojection_px[:, limb]
        rep = rep[np.isfinite(rep)]
        placed = self.placement.placed
        return {
            "intrinsics": self.camera.to_dict(),
            "frames_placed": int(placed.sum()), "frames": int(placed.size),
            "frames_relabelled_left_right": int(self.relabelled.sum()),
            "placement_rms_px": _median(self.placement.rms_px),
            "reprojection_px": {"median": _r(np.median(rep)) if rep.size else None,
                                "p90": _r(np.percentile(rep, 90)) if rep.size else None},
            "floor": self.floor.summary() if self.floor is not None else None,
            "height_scale": _r(self.height_scale, 4),
            **self.camera.uncertainty(),
            "warnings": list(self.warnings),
        }


def _r(v, n: int = 2):
    return None if v is None or not np.isfinite(v) else round(float(v), n)


def _median(v: FloatArray):
    v = v[np.isfinite(v)]
    return _r(np.median(v)) if v.size else None


def _contacts(floor: Floor, F: int) -> Contacts:
    """The floor's resting feet as the fit's term (f): each foot landmark's resting height
    is its median height over its contacts."""
    resting = np.zeros((F, len(Landmark)), dtype=bool)
    height = np.zeros(len(Landmark))
    resting[:, [int(j) for j in FOOT_POINTS]] = floor.contacts
    return Contacts(floor.normal, floor.offset_m, resting, height)


def _resting_heights(floor: Floor, points: FloatArray) -> Contacts:
    c = _contacts(floor, points.shape[0])
    h = floor.height(points)
    height = c.height_m.copy()
    for j in FOOT_POINTS:
        sel = c.resting[:, j] & np.isfinite(h[:, j])
        height[j] = float(np.median(h[sel, j])) if sel.any() else 0.0
    return Contacts(c.normal, c.offset_m, c.resting, height)


def _floor(points: FloatArray, fps: float, s: FloorSettings, visibility: FloatArray
           ) -> tuple[Floor | None, str | None]:
    try:
        return fit_floor(points, fps, s, visibility), None
    except FloorError as err:
        return None, str(err)


def process_monocular(keypoints: npt.ArrayLike, world: npt.ArrayLike, camera: MonoCamera,
                      fps: float, settings: MonocularSettings | None = None,
                      where: str = "camera 0") -> MonocularResult:
    """A single-camera take in 3D (module docstring).

    Parameters
    ----------
    keypoints : array of shape (F, 33, 3)
        Pixel x, pixel y (as the camera delivered them, with lens distortion), visibility.
    world : array of shape (F, 33, 3)
        MediaPipe world landmarks of the same frames.
    camera : MonoCamera
    fps : float
    settings : MonocularSettings, optional
    where : str
        The source, for messages.

    Raises
    ------
    MonocularError
        No frame shows the person's shoulders and hips with enough other landmarks.
    """
    s = settings or MonocularSettings()
    kp = np.asarray(keypoints, dtype=np.float64)
    wl = np.asarray(world, dtype=np.float64)
    if kp.ndim != 3 or kp.shape[1:] != (len(Landmark), 3) or wl.shape != kp.shape:
        raise ValueError(f"keypoints and world must have shape (F, 33, 3), got {kp.shape} "
                         f"and {wl.shape}")
    if not fps > 0:
        raise UsageError(f"fps must be positive, got {fps}")
    flipped = mirrored_frames(wl)  # MediaPipe's front taken for the back
    kp, wl = mirror(kp, flipped), mirror(wl, flipped)
    scale = None
    if s.subject_height_m is not None:
        try:
            scale = height_scale(wl, s.subject_height_m)
        except ValueError as err:
            raise MonocularError(f"{where}: {err}") from err
        wl = wl * scale
    cam = camera.camera
    pixels = cam.undistort_points(kp[..., :2])
    vis = kp[..., 2]
    placement = place_body(wl, pixels, vis, cam.matrix)
    if not placement.placed.any():
        raise MonocularError(f"{where}: no frame shows the person's shoulders and hips (and "
                             "enough other landmarks) to place them in 3D")
    placed = placement.apply(wl)
    notes: list[str] = []
    share = placement.placed.mean()
    if share < 0.5:
        notes.append(f"the person is placed in 3D in only {100 * share:.0f} % of the frames")
    floor, why = _floor(placed, fps, s.floor, vis)
    fitted = placed
    lengths = take_bone_lengths(pixels, vis, placed, cam.matrix, s.fit)
    if s.fit is not None:
        root = _root_depth(placed, fps, s.root_cutoff_hz)
        contacts = _resting_heights(floor, placed) if floor is not None else None
        fitted = fit_skeleton(pixels, vis, placed, root, cam.matrix, fps, lengths, contacts,
                              s.fit)
        refit, why_refit = _floor(fitted, fps, s.floor, vis)
        if refit is not None or floor is None:
            floor, why = refit, why_refit
    room = None
    if floor is None:
        notes.append(f"no floor found ({why}): positions stay in the camera's frame, up "
                     "assumed to be the image's up; no walking path in the room")
        raw, frame, up = fitted, _camera_frame(cam.name, camera.source, why), CAMERA_UP_AXIS
    else:
        room = room_frame(floor)
        raw = room.to_room(fitted)
        frame, up = _room_frame(cam.name, camera, floor), ROOM_UP_AXIS
        notes.extend(w for w in (camera_moved(floor, s.floor), floor_uncertain(floor, s.floor))
                     if w)
    if camera.assumed:
        notes.append("the camera's intrinsics are assumed (no calibration): distances "
                     "towards or away from the camera may be off by about "
                     f"{100 * camera.focal_uncertainty:.0f} %")
    points = fill_gaps(raw, fps, s.max_gap_s)
    if s.cutoff_hz is not None and points.shape[0] >= 3:
        points = butterworth_zero_phase(points, fps, min(s.cutoff_hz, 0.45 * fps))
    return MonocularResult(points, raw, fitted, placement, floor, room, frame, up,
                           _reprojection(fitted, pixels, cam.matrix), lengths, camera,
                           flipped, tuple(notes), height_scale=scale)


def _root_depth(placed: FloatArray, fps: float, cutoff_hz: float) -> FloatArray:
    """The placement's pelvis distance, gaps bridged and zero-phase low-passed; (F,)."""
    z = 0.5 * (placed[:, Landmark.LEFT_HIP, 2] + placed[:, Landmark.RIGHT_HIP, 2])
    filled = fill_gaps(z[:, None], fps, max_gap_s=1.0)[:, 0]
    if filled.size < 3:
        return filled
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return butterworth_zero_phase(filled, fps, min(cutoff_hz, 0.45 * fps))


def _reprojection(points: FloatArray, pixels: FloatArray, matrix: FloatArray) -> FloatArray:
    """Pixel distance (F, 33) of camera-frame points from undistorted 2D landmarks."""
    return np.linalg.norm(project(points, matrix) - pixels, axis=-1)


def _room_frame(name: str, camera: MonoCamera, floor: Floor) -> str:
    return (f"room frame from one camera ({name}): floor fitted to "
            f"{int(floor.contacts.sum())} foot contacts, origin on the floor below the camera "
            f"({floor.camera_height_m:.2f} m below it), x along the camera's view, y to its "
            f"left, z up, metres; intrinsics {camera.source}")


def _camera_frame(name: str, source: str, why: str | None) -> str:
    return (f"camera frame of {name} (x right, y down, z forward, metres; no floor: {why}); "
            f"intrinsics {source}")
