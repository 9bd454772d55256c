"""Which way the person faces each camera, from the triangulated torso.

MediaPipe draws a face even on the back of a head: a camera behind the person reports eyes,
nose and mouth where there are none, and two such cameras can agree with each other well
enough to outvote the cameras in front. The torso tells them apart: its forward direction is
``(left_hip - right_hip) x (mid_shoulder - mid_hip)`` (z up, person's left at -x when facing
+y), and a camera whose direction from the shoulders points against it sees the back.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from iaso.rig import Rig
from iaso.skeleton import Landmark

FloatArray = npt.NDArray[np.float64]

#: Landmarks only a camera in front of the person can see (nose, eyes, mouth; not the ears).
FACE: tuple[Landmark, ...] = (
    Landmark.NOSE, Landmark.LEFT_EYE_INNER, Landmark.LEFT_EYE, Landmark.LEFT_EYE_OUTER,
    Landmark.RIGHT_EYE_INNER, Landmark.RIGHT_EYE, Landmark.RIGHT_EYE_OUTER,
    Landmark.MOUTH_LEFT, Landmark.MOUTH_RIGHT,
)


def facing_cosine(rig: Rig, points: FloatArray) -> FloatArray:
    """Cosine between the body's forward direction and each camera's direction.

    Parameters
    ----------
    rig : Rig with C cameras.
    points : ndarray of shape (F, 33, 3)
        Triangulated landmarks (hips and shoulders are used).

    Returns
    -------
    ndarray of shape (C, F): +1 camera straight ahead of the person, -1 straight behind;
    NaN where a hip or shoulder is missing.
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 3 or p.shape[1:] != (len(Landmark), 3):
        raise ValueError(f"points must have shape (F, {len(Landmark)}, 3), got {p.shape}")
    L = Landmark
    mid_hip = (p[:, L.LEFT_HIP] + p[:, L.RIGHT_HIP]) / 2
    mid_shoulder = (p[:, L.LEFT_SHOULDER] + p[:, L.RIGHT_SHOULDER]) / 2
    forward = np.cross(p[:, L.LEFT_HIP] - p[:, L.RIGHT_HIP], mid_shoulder - mid_hip)
    to_cam = np.stack([cam.position for cam in rig.cameras])[:, None, :] - mid_shoulder[None]
    with np.errstate(invalid="ignore", divide="ignore"):
        forward /= np.linalg.norm(forward, axis=-1, keepdims=True)
        to_cam /= np.linalg.norm(to_cam, axis=-1, keepdims=True)
    return np.einsum("fi,cfi->cf", forward, to_cam)
