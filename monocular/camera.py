"""The one camera of a single-camera take: its intrinsics, measured or assumed.

Metric 3D from one view needs the focal length: with a wrong one, distances along the
camera's axis scale by the ratio of the true to the assumed focal length (lateral
distances do not change). The intrinsics come from ``iaso calibrate intrinsics`` (any
one-camera entry of a calibration TOML); without them a pinhole with
`monocular.DEFAULT_FIELD_OF_VIEW_DEG` across the longer image side is *assumed*, the principal point
at the image centre and no lens distortion, and every result says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from iaso.errors import CalibrationError, UsageError
from iaso.rig import Camera, Rig
from monocular import DEFAULT_FIELD_OF_VIEW_DEG

#: Relative 1-sigma uncertainty of an assumed focal length (the spread above).
ASSUMED_FOCAL_UNCERTAINTY = 0.25
#: Relative 1-sigma uncertainty of the body's scale, and so of every distance and speed one
#: camera measures: MediaPipe's world landmarks are an average-sized body (the pose2sim
#: demo's subject was placed 6-9 % too close by each of its four cameras).
BODY_SCALE_UNCERTAINTY = 0.08


def project(points: npt.ArrayLike, matrix: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Pixels (..., 2) of camera-frame points (..., 3) through the intrinsic ``matrix``
    (no lens distortion: the undistorted image); NaN stays NaN."""
    with np.errstate(invalid="ignore", divide="ignore"):
        h = np.asarray(points, dtype=np.float64) @ np.asarray(matrix, dtype=np.float64).T
        return h[..., :2] / h[..., 2:3]


@dataclass(frozen=True)
class MonoCamera:
    """The camera of a single-camera take, in its own frame (x right, y down, z forward).

    camera : `iaso.rig.Camera` with identity pose (world = camera frame).
    source : where the intrinsics come from (a file and camera name, or the assumption).
    assumed : True when the intrinsics are the field-of-view default, not measured.
    """

    camera: Camera
    source: str
    assumed: bool

    @property
    def focal_uncertainty(self) -> float:
        """Relative 1-sigma uncertainty of the focal length (0 when measured)."""
        return ASSUMED_FOCAL_UNCERTAINTY if self.assumed else 0.0

    @property
    def distance_uncertainty(self) -> float:
        """Relative 1-sigma uncertainty of distances and speeds measured with this camera:
        the body's scale and, for assumed intrinsics, the focal length (which scales the
        distances along the view)."""
        return math.hypot(BODY_SCALE_UNCERTAINTY, self.focal_uncertainty)

    def uncertainty(self) -> dict:
        """JSON-ready: the relative uncertainties (``quality.monocular`` of a session)."""
        return {"distance_uncertainty_rel": round(self.distance_uncertainty, 3),
                "body_scale_uncertainty_rel": BODY_SCALE_UNCERTAINTY,
                "focal_uncertainty_rel": self.focal_uncertainty}

    def to_dict(self) -> dict:
        """JSON-ready description for ``session.json``."""
        c = self.camera
        return {"name": c.name, "size": list(c.size), "matrix": c.matrix.tolist(),
                "distortions": c.distortions.tolist(), "source": self.source,
                "assumed": self.assumed}

    @classmethod
    def from_dict(cls, data: dict, where: str) -> MonoCamera:
        """Inverse of `to_dict`; `CalibrationError` naming ``where`` when a field is bad."""
        try:
            cam = Camera(str(data["name"]), tuple(data["size"]), np.asarray(data["matrix"]),
                         np.asarray(data["distortions"]))
            return cls(cam, str(data["source"]), bool(data["assumed"]))
        except (KeyError, TypeError, ValueError) as err:
            raise CalibrationError(f"{where}: not a camera description ({err})") from err


def assumed_camera(name: str, size: tuple[int, int],
                   field_of_view_deg: float = DEFAULT_FIELD_OF_VIEW_DEG) -> MonoCamera:
    """A pinhole camera of ``size`` (width, height) px with ``field_of_view_deg`` across its
    longer side, principal point at the centre, no distortion; flagged as assumed.

    `UsageError` when the frame size is unknown (not positive) or the angle is not in
    (10, 170) degrees.
    """
    w, h = int(size[0]), int(size[1])
    if w <= 0 or h <= 0:
        raise UsageError(f"{name}: frame size unknown ({w}x{h}); a single-camera 3D path needs "
                         "the camera's intrinsics (iaso calibrate intrinsics) or its frame "
                         "size for a field-of-view default")
    if not 10.0 < field_of_view_deg < 170.0:
        raise UsageError(f"field of view must be between 10 and 170 degrees, got "
                         f"{field_of_view_deg:g}")
    f = 0.5 * max(w, h) / math.tan(math.radians(field_of_view_deg) / 2)
    K = np.array([[f, 0.0, w / 2], [0.0, f, h / 2], [0.0, 0.0, 1.0]])
    src = (f"assumed: {field_of_view_deg:g} deg field of view across the longer side "
           f"(focal length {f:.0f} px), no lens distortion")
    return MonoCamera(Camera(name, (w, h), K), src, assumed=True)


def measured_camera(rig: Rig, name: str | None, where: str) -> MonoCamera:
    """The camera of an intrinsics file (``iaso calibrate intrinsics`` output) for a source.

    With one camera in ``rig`` that one; otherwise the one called ``name``. Its pose is
    dropped (the take is reconstructed in the camera's own frame). `CalibrationError` when
    ``name`` does not pick exactly one camera.
    """
    if len(rig) == 1:
        cam = rig.cameras[0]
    else:
        hits = [c for c in rig.cameras if c.name == name]
        if not hits:
            raise CalibrationError(f"{where}: {len(rig)} cameras ({', '.join(rig.names)}) and "
                                   f"none is called {name!r}; name the camera to use "
                                   "(--intrinsics-camera)")
        cam = hits[0]
    own = Camera(cam.name, cam.size, cam.matrix, cam.distortions)
    return MonoCamera(own, f"{where} [{cam.name}]", assumed=False)
