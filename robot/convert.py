"""From numpy poses to ROS 2 messages and back (no DDS, no threads, no I/O).

Stamps come from the capture clock: the unix time a frame was grabbed becomes
``builtin_interfaces/Time``. Missing landmarks (NaN) are left out of the skeleton and a
position is published only when both hips are known.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from iaso.errors import IasoError
from iaso.skeleton import BONES, N_LANDMARKS, Landmark
from robot import msgs

FloatArray = npt.NDArray[np.float64]

#: Marker colours by body side (rviz and Foxglove draw them per point / per line vertex).
SIDE_COLOURS = {"left": (0.15, 0.45, 1.0, 1.0), "right": (1.0, 0.3, 0.15, 1.0),
                "centre": (0.9, 0.9, 0.9, 1.0)}
LANDMARK_DIAMETER_M = 0.05
BONE_WIDTH_M = 0.02
MARKER_LIFETIME_S = 0.5  # a skeleton that stops coming disappears instead of freezing


class SampleError(IasoError):
    """A received message does not hold what its type promises (the sample is dropped)."""


def stamp(unix_time_s: float) -> msgs.Time:
    """Unix seconds -> ``builtin_interfaces/Time`` (nanoseconds rounded, carried into sec)."""
    if not math.isfinite(unix_time_s):
        raise ValueError(f"a stamp needs a finite time, got {unix_time_s}")
    sec = math.floor(unix_time_s)
    nanosec = round((unix_time_s - sec) * 1e9)  # the difference is exact; t * 1e9 is not
    if nanosec >= 1_000_000_000:
        sec, nanosec = sec + 1, nanosec - 1_000_000_000
    return msgs.Time(int(sec), int(nanosec))


def stamp_ns(unix_time_s: float) -> int:
    """Unix seconds -> integer nanoseconds, exactly as `stamp` rounds them."""
    t = stamp(unix_time_s)
    return t.sec * 1_000_000_000 + t.nanosec


def stamp_to_unix(t: msgs.Time) -> float:
    return t.sec + t.nanosec * 1e-9


def posture_message(label: str) -> msgs.String:
    return msgs.String(data=label)


def pelvis(points: FloatArray) -> FloatArray | None:
    """Mid-hip of ``points`` (33, 3), or None when either hip is missing."""
    hips = points[[Landmark.LEFT_HIP, Landmark.RIGHT_HIP]]
    if not np.isfinite(hips).all():
        return None
    return hips.mean(axis=0)


def position_message(points: FloatArray, unix_time_s: float,
                     frame_id: str) -> msgs.PointStamped | None:
    """``geometry_msgs/PointStamped`` of the pelvis; None when a hip is missing."""
    p = pelvis(points)
    if p is None:
        return None
    return msgs.PointStamped(msgs.Header(stamp(unix_time_s), frame_id),
                             msgs.Point(float(p[0]), float(p[1]), float(p[2])))


def _colour(lm: Landmark) -> msgs.ColorRGBA:
    return msgs.ColorRGBA(*SIDE_COLOURS[lm.side])


def skeleton_message(points: FloatArray, unix_time_s: float, frame_id: str,
                     namespace: str = "iaso", *, distro: str = "galactic"):
    """Landmarks as one SPHERE_LIST marker and bones as one LINE_LIST marker.

    points : ndarray of shape (33, 3)
        Metres in the world frame ``frame_id``; NaN rows are left out.
    distro : one of `msgs.DISTROS`, the ``visualization_msgs`` layout to build.
    """
    if distro not in msgs.MARKER_TYPES:
        raise ValueError(f"distro must be one of {', '.join(msgs.DISTROS)}, got {distro!r}")
    marker, marker_array = msgs.MARKER_TYPES[distro]
    if points.shape != (N_LANDMARKS, 3):
        raise ValueError(f"points must have shape ({N_LANDMARKS}, 3), got {points.shape}")
    header = msgs.Header(stamp(unix_time_s), frame_id)
    lifetime = msgs.Duration(0, int(MARKER_LIFETIME_S * 1e9))
    ok = np.isfinite(points).all(axis=1)
    joints = marker(
        header=header, ns=f"{namespace}/landmarks", id=0, type=msgs.MARKER_SPHERE_LIST,
        action=msgs.MARKER_ADD,
        scale=msgs.Vector3(LANDMARK_DIAMETER_M, LANDMARK_DIAMETER_M, LANDMARK_DIAMETER_M),
        color=msgs.ColorRGBA(*SIDE_COLOURS["centre"]), lifetime=lifetime,
        points=[msgs.Point(*map(float, points[lm])) for lm in Landmark if ok[lm]],
        colors=[_colour(lm) for lm in Landmark if ok[lm]])
    bone_points: list[msgs.Point] = []
    bone_colours: list[msgs.ColorRGBA] = []
    for a, b in BONES:
        if ok[a] and ok[b]:
            bone_points += [msgs.Point(*map(float, points[a])), msgs.Point(*map(float, points[b]))]
            bone_colours += [_colour(a), _colour(b)]
    bones = marker(
        header=header, ns=f"{namespace}/bones", id=1, type=msgs.MARKER_LINE_LIST,
        action=msgs.MARKER_ADD, scale=msgs.Vector3(BONE_WIDTH_M, 0.0, 0.0),
        color=msgs.ColorRGBA(*SIDE_COLOURS["centre"]), lifetime=lifetime,
        points=bone_points, colors=bone_colours)
    return marker_array([joints, bones])


def _flat(values: FloatArray, name: str) -> list[float]:
    arr = np.asarray(values, dtype=np.float64)
    if arr.shape != (N_LANDMARKS, 3):
        raise ValueError(f"{name} must have shape ({N_LANDMARKS}, 3), got {arr.shape}")
    return arr.ravel().tolist()


def keypoints_message(camera: str, frame_index: int, time_s: float, time_base: int,
                      unix_time_s: float, fps: float, size: tuple[int, int],
                      keypoints: FloatArray, world: FloatArray) -> msgs.Keypoints2D:
    """One camera frame's landmarks (``keypoints``, ``world`` of shape (33, 3))."""
    return msgs.Keypoints2D(
        header=msgs.Header(stamp(unix_time_s), camera), frame_index=int(frame_index),
        time_s=float(time_s), time_base=int(time_base), fps=float(fps), width=int(size[0]),
        height=int(size[1]), status=msgs.STATUS_FRAME,
        keypoints=_flat(keypoints, "keypoints"), world=_flat(world, "world"))


def end_of_stream_message(camera: str, unix_time_s: float, time_base: int,
                          fps: float, size: tuple[int, int]) -> msgs.Keypoints2D:
    return msgs.Keypoints2D(header=msgs.Header(stamp(unix_time_s), camera),
                            time_base=int(time_base), fps=float(fps), width=int(size[0]),
                            height=int(size[1]), status=msgs.STATUS_END_OF_STREAM)


@dataclass(frozen=True)
class CameraSample:
    """A checked ``Keypoints2D`` frame: keypoints and world of shape (33, 3)."""

    camera: str
    frame_index: int
    time_s: float
    time_base: int
    unix_time_s: float
    fps: float
    size: tuple[int, int]
    keypoints: FloatArray
    world: FloatArray


def parse_keypoints(msg: msgs.Keypoints2D) -> CameraSample:
    """Check a received frame message; `SampleError` says what is wrong with it."""
    name = msg.header.frame_id
    if not name:
        raise SampleError("Keypoints2D.header.frame_id (camera name) is empty")
    if msg.status != msgs.STATUS_FRAME:
        raise SampleError(f"{name}: Keypoints2D.status must be FRAME (0), got {msg.status}")
    if msg.time_base not in (msgs.TIME_MEDIA, msgs.TIME_WALL):
        raise SampleError(f"{name}: Keypoints2D.time_base must be 0 or 1, got {msg.time_base}")
    for field_name in ("keypoints", "world"):
        n = len(getattr(msg, field_name))
        if n != 3 * N_LANDMARKS:
            raise SampleError(f"{name}: Keypoints2D.{field_name} must hold "
                              f"{3 * N_LANDMARKS} values (33 x 3), got {n}")
    if msg.width == 0 or msg.height == 0:
        raise SampleError(f"{name}: Keypoints2D image size must be > 0, got "
                          f"{msg.width}x{msg.height}")
    if not (math.isfinite(msg.time_s) and math.isfinite(msg.fps) and msg.fps > 0):
        raise SampleError(f"{name}: Keypoints2D.time_s and fps must be finite (fps > 0), "
                          f"got {msg.time_s}, {msg.fps}")
    kp = np.asarray(msg.keypoints, dtype=np.float64).reshape(N_LANDMARKS, 3)
    world = np.asarray(msg.world, dtype=np.float64).reshape(N_LANDMARKS, 3)
    return CameraSample(name, int(msg.frame_index), float(msg.time_s), int(msg.time_base),
                        stamp_to_unix(msg.header.stamp), float(msg.fps),
                        (int(msg.width), int(msg.height)), kp, world)
