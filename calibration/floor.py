"""World frame from a board lying on the floor: origin at the board frame's origin, Z up.

The board frame has z pointing into the board (see `calibration.boards`), so on the floor
the natural world is ``(x, -y, -z)`` of the board: x along its first row, z up. A plane fixes
the up direction only up to sign (the planar mirror ambiguity: a board seen "through the
floor" fits as well), and a single view of a plane has two pose solutions (IPPE). Every
candidate is therefore checked, and rejected, with a message, when it puts a camera below the
floor or the board behind a camera. Nothing here guesses silently: with no valid candidate,
`CalibrationError` says why.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import cv2
import numpy as np
import numpy.typing as npt
from scipy.spatial.transform import Rotation

from calibration.boards import Board
from calibration.detection import Detection
from calibration.poses import fit_rigid, invert
from iaso.errors import CalibrationError
from iaso.rig import Camera, Rig

log = logging.getLogger(__name__)

FloatArray = npt.NDArray[np.float64]
#: world = FLIP @ board: z out of the printed side, towards the cameras.
FLIP = np.diag([1.0, -1.0, -1.0])
MIN_HEIGHT_M = 0.05


@dataclass
class Candidate:
    """A pose of the floor board in the rig's frame: ``x_rig = R x_board + t``."""

    R: FloatArray
    t: FloatArray
    source: str
    error_px: float = 0.0


@dataclass
class FloorResult:
    """The rig in the floor frame and what was rejected on the way.

    Attributes
    ----------
    rig : Rig
        World frame "floor board", up axis "+z".
    heights_m : ndarray of shape (C,)
        Camera heights above the floor.
    rejected : list of str
        One line per candidate rejected, and why.
    """

    rig: Rig
    heights_m: FloatArray
    rejected: list[str] = field(default_factory=list)


def board_candidates(rig: Rig, board: Board,
                     detections: list[Detection | None]) -> list[Candidate]:
    """Poses of the board seen once by the rig's cameras (None where unseen).

    Two or more cameras: corners triangulated, then a rigid fit. One camera: both IPPE
    solutions.
    """
    if len(detections) != len(rig):
        raise CalibrationError(f"floor: {len(detections)} views for {len(rig)} cameras")
    seen = [k for k, d in enumerate(detections) if d is not None]
    if not seen:
        raise CalibrationError("floor: no camera sees the board on the floor")
    obj = board.object_points()
    if len(seen) >= 2:
        pts = np.full((len(rig), board.n_corners, 2), np.nan)
        for k in seen:
            pts[k, detections[k].ids] = detections[k].corners_px
        X = rig.triangulate(pts)
        ok = np.isfinite(X).all(axis=1)
        if ok.sum() < 4:
            raise CalibrationError(f"floor: only {int(ok.sum())} board corners are seen by two "
                                   f"cameras; need 4 or more")
        R, t = fit_rigid(obj[ok], X[ok])
        err = np.nanmean(rig.reprojection_error(X, pts))
        return [Candidate(R, t, f"triangulated by {len(seen)} cameras", float(err))]
    k = seen[0]
    cam, det = rig.cameras[k], detections[k]
    _, rvecs, tvecs, errs = cv2.solvePnPGeneric(obj[det.ids], det.corners_px, cam.matrix,
                                               cam.distortions, flags=cv2.SOLVEPNP_IPPE)
    out = []
    Rc, tc = cam.rotation_matrix, cam.translation
    for n, (rv, tv) in enumerate(zip(rvecs, tvecs, strict=True)):
        Rcb = Rotation.from_rotvec(rv.ravel()).as_matrix()
        Rinv, tinv = invert(Rc, tc)  # camera -> rig
        out.append(Candidate(Rinv @ Rcb, Rinv @ tv.ravel() + tinv,
                             f"{cam.name} PnP solution {n + 1}", float(np.ravel(errs)[n])))
    return out


def level_rig(rig: Rig, board: Board, candidates: list[Candidate],
              seen_by: list[int] | None = None) -> FloorResult:
    """Re-express ``rig`` in the floor frame of the first valid candidate.

    Parameters
    ----------
    seen_by : camera indices that saw the board (its depth is checked there); all if None.
    """
    seen_by = list(range(len(rig))) if seen_by is None else seen_by
    obj = board.object_points()
    centres = np.array([c.position for c in rig.cameras])
    rejected: list[str] = []
    valid = []
    for cand in candidates:
        pts = obj @ cand.R.T + cand.t
        behind = [rig.cameras[k].name for k in seen_by
                  if np.median(rig.cameras[k].depth(pts)) <= 0]
        for flip, label in ((FLIP, "printed side up"), (np.eye(3), "printed side down")):
            A = flip @ cand.R.T  # world <- rig rotation
            b = -A @ cand.t
            heights = centres @ A[2] + b[2]
            below = [f"{rig.cameras[k].name} ({heights[k]:+.2f} m)"
                     for k in range(len(rig)) if heights[k] < MIN_HEIGHT_M]
            if behind:
                rejected.append(f"{cand.source}, {label}: board behind {', '.join(behind)}")
            elif below:
                rejected.append(f"{cand.source}, {label}: puts {', '.join(below)} below the "
                                f"floor (planar mirror ambiguity)")
            else:
                valid.append((cand.error_px, A, b, heights))
    for line in rejected:
        log.info("floor: rejected %s", line)
    if not valid:
        raise CalibrationError(
            "floor: no solution keeps every camera above the floor with the board in front "
            "of it (" + "; ".join(rejected) + "): is the board flat on the floor, and are "
            "all cameras on the same side of it?")
    _, A, b, heights = min(valid, key=lambda v: v[0])
    return FloorResult(transform_rig(rig, A, b, "floor board"), heights, rejected)


def transform_rig(rig: Rig, A: FloatArray, b: FloatArray, world_frame: str) -> Rig:
    """The same cameras in a new world: ``x_new = A x_old + b`` (A a rotation)."""
    cams = []
    for c in rig.cameras:
        R = c.rotation_matrix @ A.T
        t = c.translation - R @ b
        cams.append(Camera(c.name, c.size, c.matrix, c.distortions,
                           Rotation.from_matrix(R).as_rotvec(), t))
    meta = dict(rig.metadata)
    meta["previous_world_frame"] = rig.world_frame
    return Rig(cams, world_frame=world_frame, up_axis="+z", metadata=meta)


def floor_from_detections(rig: Rig, board: Board,
                          detections: list[Detection | None]) -> FloorResult:
    """`board_candidates` then `level_rig`: the usual entry point."""
    seen = [k for k, d in enumerate(detections) if d is not None]
    result = level_rig(rig, board, board_candidates(rig, board, detections), seen)
    log.info("floor: camera heights %s", ", ".join(
        f"{c.name} {h:.2f} m" for c, h in zip(rig.cameras, result.heights_m, strict=True)))
    return result
