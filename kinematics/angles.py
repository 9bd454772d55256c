"""Joint angles of the MediaPipe skeleton, in degrees, with one written definition each.

The definitions (which landmarks, which plane, which sign) are in ``docs/angles.md`` and in
`ANGLES`; they follow the ISB recommendations (Wu et al. 2002, 2005: flexion about the
proximal segment's lateral axis first, then abduction about the floating axis) as far as a
skeleton without pelvic or scapular markers allows. Segment frames, from the landmarks:

* **pelvis** (hips): lateral axis ``r`` from the left to the right hip; superior axis ``s``
  the hips-to-shoulders midline made perpendicular to ``r``; anterior ``a = s x r``. Two hip
  landmarks fix no pelvic tilt, so the pelvis takes its sagittal orientation from the trunk
  and hip flexion is the thigh's angle to the trunk.
* **thorax** (shoulders): the same with the shoulder line as lateral axis.
* **heading** (trunk to the vertical): ``U`` the session's up axis; lateral ``r_h`` the hip
  line projected on the floor plane; anterior ``U x r_h``.

Every angle is NaN where a landmark it needs is missing (NaN), so any frame -- a whole
recording or a single pose -- can be passed. Pure numpy; no I/O.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from iaso.errors import UsageError
from iaso.session import UP_AXES
from iaso.skeleton import N_LANDMARKS, Landmark

FloatArray = npt.NDArray[np.float64]

L = Landmark
#: Where a Cardan sequence (flexion, then abduction) loses its flexion: a segment within
#: this many degrees of the lateral axis has no defined flexion (gimbal lock), so NaN.
GIMBAL_LIMIT_DEG = 80.0


@dataclass(frozen=True)
class AngleDefinition:
    """One column of `joint_angles`: its name, the landmarks it needs, where it is measured
    and what a positive value means (the text of ``docs/angles.md``)."""

    name: str
    landmarks: tuple[Landmark, ...]
    plane: str
    positive: str


_HIPS = (L.LEFT_HIP, L.RIGHT_HIP)
_SHOULDERS = (L.LEFT_SHOULDER, L.RIGHT_SHOULDER)
_TRUNK = _HIPS + _SHOULDERS


def _side(name: str, side: str) -> Landmark:
    return Landmark[f"{side.upper()}_{name}"]


def _definitions() -> tuple[AngleDefinition, ...]:
    out = [
        AngleDefinition("trunk_flexion_deg", _TRUNK, "sagittal plane of the heading frame",
                        "hips-to-shoulders midline leaning forward of the vertical"),
        AngleDefinition("trunk_lateral_lean_deg", _TRUNK, "out of the heading sagittal plane",
                        "midline leaning towards the right side"),
        AngleDefinition("trunk_inclination_deg", _TRUNK, "3D angle to the up axis",
                        "always >= 0: any lean of the midline from the vertical"),
        AngleDefinition("trunk_rotation_deg", _TRUNK, "floor plane (about the up axis)",
                        "shoulder line turned to the left of the hip line (seen from above, "
                        "counter-clockwise)"),
        AngleDefinition("pelvis_obliquity_deg", _HIPS, "hip line to the floor plane",
                        "right hip higher than the left"),
    ]
    for side in ("left", "right"):
        hip, knee, ankle = (_side(n, side) for n in ("HIP", "KNEE", "ANKLE"))
        heel, toe = _side("HEEL", side), _side("FOOT_INDEX", side)
        shoulder, elbow, wrist = (_side(n, side) for n in ("SHOULDER", "ELBOW", "WRIST"))
        out += [
            AngleDefinition(f"{side}_hip_flexion_deg", (*_TRUNK, knee),
                            "pelvis sagittal plane (about the pelvis lateral axis)",
                            "knee forward of the trunk line (flexion; negative = extension)"),
            AngleDefinition(f"{side}_hip_abduction_deg", (*_TRUNK, knee),
                            "out of the pelvis sagittal plane (floating axis)",
                            "knee away from the midline (abduction; negative = adduction)"),
            AngleDefinition(f"{side}_knee_flexion_deg", (hip, knee, ankle),
                            "plane of hip, knee and ankle",
                            "shank behind the thigh line (flexion; negative = hyperextension)"),
            AngleDefinition(f"{side}_ankle_dorsiflexion_deg", (knee, ankle, heel, toe),
                            "plane of the shank and the foot (heel to toe)",
                            "toes towards the shin from foot perpendicular to the shank "
                            "(dorsiflexion; negative = plantarflexion)"),
            AngleDefinition(f"{side}_shoulder_flexion_deg", (*_TRUNK, elbow),
                            "thorax sagittal plane (about the thorax lateral axis)",
                            "elbow forward of the trunk line (flexion; negative = extension)"),
            AngleDefinition(f"{side}_shoulder_abduction_deg", (*_TRUNK, elbow),
                            "out of the thorax sagittal plane (floating axis)",
                            "elbow away from the midline (abduction; negative = adduction)"),
            AngleDefinition(f"{side}_elbow_flexion_deg", (shoulder, elbow, wrist),
                            "plane of shoulder, elbow and wrist",
                            "always >= 0: forearm bent from the upper-arm line"),
        ]
    return tuple(out)


#: The columns of `joint_angles`, in order.
ANGLES: tuple[AngleDefinition, ...] = _definitions()
ANGLE_NAMES: tuple[str, ...] = tuple(d.name for d in ANGLES)
N_ANGLES = len(ANGLES)
del L


def up_vector(up_axis: str) -> FloatArray:
    """Unit vector of an up axis such as ``"+z"`` or ``"-y"``.

    Raises
    ------
    UsageError
        When ``up_axis`` is not one of `iaso.session.UP_AXES`.
    """
    if up_axis not in UP_AXES:
        raise UsageError(f"up axis must be one of {', '.join(UP_AXES)}, got {up_axis!r}")
    v = np.zeros(3)
    v["xyz".index(up_axis[1])] = 1.0 if up_axis[0] == "+" else -1.0
    return v


def _dot(a: FloatArray, b: FloatArray) -> FloatArray:
    return np.einsum("...i,...i->...", a, b)


def _unit(v: FloatArray) -> FloatArray:
    """v / |v| for vectors (..., 3); NaN where v is missing or zero."""
    with np.errstate(invalid="ignore", divide="ignore"):
        n = np.sqrt(_dot(v, v))[..., None]
        return np.where(n > 0, v / n, np.nan)


def angle_between_deg(a: npt.ArrayLike, b: npt.ArrayLike) -> FloatArray:
    """Angle (degrees, 0..180) between vectors of shape (..., 3); NaN where either is
    missing or zero."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = _dot(a, b) / np.sqrt(_dot(a, a) * _dot(b, b))
    return np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))


def _perpendicular(v: FloatArray, axis: FloatArray) -> FloatArray:
    """Unit part of ``v`` perpendicular to the unit ``axis`` (both (..., 3))."""
    return _unit(v - _dot(v, axis)[..., None] * axis)


def _asin_deg(x: FloatArray) -> FloatArray:
    return np.degrees(np.arcsin(np.clip(x, -1.0, 1.0)))


def _atan2_deg(y: FloatArray, x: FloatArray) -> FloatArray:
    return np.degrees(np.arctan2(y, x))


@dataclass(frozen=True)
class _Frame:
    """Anatomical axes (N, 3): anterior, superior, right."""

    anterior: FloatArray
    superior: FloatArray
    right: FloatArray


def _segment_frame(left: FloatArray, right: FloatArray, midline: FloatArray) -> _Frame:
    """Frame of a segment whose lateral axis runs left -> right and whose long axis is the
    ``midline`` (made perpendicular to it)."""
    r = _unit(right - left)
    s = _perpendicular(midline, r)
    return _Frame(np.cross(s, r), s, r)


def _cardan(segment: FloatArray, frame: _Frame, lateral_sign: float) -> tuple[FloatArray,
                                                                              FloatArray]:
    """Flexion about the frame's lateral axis, then abduction out of its sagittal plane, of
    a distal segment pointing down at 0 (degrees, both (N,)); flexion NaN near gimbal
    lock."""
    d = _unit(segment)
    abduction = _asin_deg(lateral_sign * _dot(d, frame.right))
    flexion = _atan2_deg(_dot(d, frame.anterior), -_dot(d, frame.superior))
    return np.where(np.abs(abduction) > GIMBAL_LIMIT_DEG, np.nan, flexion), abduction


def _knee_flexion(hip: FloatArray, knee: FloatArray, ankle: FloatArray,
                  pelvis_right: FloatArray) -> FloatArray:
    """Angle between thigh and shank, negative where the shank turns forward of the thigh
    about the pelvis lateral axis (hyperextension); unsigned where the pelvis is missing."""
    thigh, shank = knee - hip, ankle - knee
    size = angle_between_deg(thigh, shank)
    turn = _dot(np.cross(thigh, shank), pelvis_right)  # < 0 for flexion, both sides
    return np.where(turn > 0, -size, size)


def _compute(p: FloatArray, up: FloatArray) -> FloatArray:
    """All angles of poses (N, 33, 3), columns in `ANGLE_NAMES` order."""
    lhip, rhip = p[:, Landmark.LEFT_HIP], p[:, Landmark.RIGHT_HIP]
    lsho, rsho = p[:, Landmark.LEFT_SHOULDER], p[:, Landmark.RIGHT_SHOULDER]
    mid_hip, mid_sho = (lhip + rhip) / 2, (lsho + rsho) / 2
    trunk = mid_sho - mid_hip
    pelvis = _segment_frame(lhip, rhip, trunk)
    thorax = _segment_frame(lsho, rsho, trunk)
    U = np.broadcast_to(up, trunk.shape)
    heading_right = _perpendicular(rhip - lhip, U)
    heading_anterior = np.cross(U, heading_right)
    t = _unit(trunk)
    shoulder_line = _perpendicular(rsho - lsho, U)
    cols = [
        _atan2_deg(_dot(t, heading_anterior), _dot(t, U)),
        _asin_deg(_dot(t, heading_right)),
        angle_between_deg(trunk, U),
        _atan2_deg(_dot(np.cross(heading_right, shoulder_line), U),
                   _dot(heading_right, shoulder_line)),
        _asin_deg(_dot(_unit(rhip - lhip), U)),
    ]
    for side, sign in (("left", -1.0), ("right", 1.0)):
        hip, knee, ankle, heel, toe, shoulder, elbow, wrist = (
            p[:, _side(n, side)] for n in ("HIP", "KNEE", "ANKLE", "HEEL", "FOOT_INDEX",
                                           "SHOULDER", "ELBOW", "WRIST"))
        hip_flex, hip_abd = _cardan(knee - hip, pelvis, sign)
        sho_flex, sho_abd = _cardan(elbow - shoulder, thorax, sign)
        cols += [
            hip_flex, hip_abd,
            _knee_flexion(hip, knee, ankle, pelvis.right),
            90.0 - angle_between_deg(knee - ankle, toe - heel),
            sho_flex, sho_abd,
            angle_between_deg(elbow - shoulder, wrist - elbow),
        ]
    return np.stack(cols, axis=1)


def joint_angles(points: npt.ArrayLike, up_axis: str) -> FloatArray:
    """The joint angles of `ANGLES` (degrees) of 3D poses.

    Parameters
    ----------
    points : array of shape (N, 33, 3) or (33, 3)
        Landmarks in any metric frame whose up axis is ``up_axis``; NaN where missing.
    up_axis : str
        One of ``+x, -x, +y, -y, +z, -z``: the direction opposite gravity in that frame
        (the session's ``up_axis``). Only the trunk-to-vertical angles and the pelvic
        obliquity use it.

    Returns
    -------
    angles : ndarray of shape (N, K) or (K,)
        Columns in `ANGLE_NAMES` order; NaN where a landmark an angle needs is missing.

    Raises
    ------
    UsageError
        When ``up_axis`` is not an up axis.
    ValueError
        When ``points`` does not have one of the shapes above.
    """
    up = up_vector(up_axis)
    p = np.asarray(points, dtype=np.float64)
    single = p.ndim == 2
    if single:
        p = p[None]
    if p.ndim != 3 or p.shape[1:] != (N_LANDMARKS, 3):
        raise ValueError(f"points must have shape (N, 33, 3) or (33, 3), got {p.shape}")
    with np.errstate(invalid="ignore"):
        out = _compute(p, up)
    return out[0] if single else out


#: (K, 33) boolean: which landmarks each angle needs.
_NEEDS = np.zeros((N_ANGLES, N_LANDMARKS), dtype=bool)
for _k, _d in enumerate(ANGLES):
    _NEEDS[_k, list(_d.landmarks)] = True
del _k, _d


def angle_confidence(landmark_confidence: npt.ArrayLike) -> FloatArray:
    """Confidence of each angle: the lowest confidence of the landmarks it needs.

    Parameters
    ----------
    landmark_confidence : array of shape (N, 33) or (33,)
        Per landmark, in [0, 1] (`kinematics.confidence`); NaN counts as 0.

    Returns
    -------
    confidence : ndarray of shape (N, K) or (K,)
        Columns in `ANGLE_NAMES` order.
    """
    c = np.nan_to_num(np.asarray(landmark_confidence, dtype=np.float64), nan=0.0)
    single = c.ndim == 1
    if single:
        c = c[None]
    if c.ndim != 2 or c.shape[1] != N_LANDMARKS:
        raise ValueError(f"landmark_confidence must have shape (N, 33) or (33,), got {c.shape}")
    out = np.where(_NEEDS[None], c[:, None, :], np.inf).min(axis=-1)
    return out[0] if single else out
