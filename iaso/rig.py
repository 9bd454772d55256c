"""The camera model and the calibrated rig (aniposelib's data model, with checks and types).

Conventions: OpenCV pinhole + distortion; ``rotation`` (Rodrigues, 3,) and ``translation``
(metres, 3,) map world to camera: ``x_cam = R @ x_world + t``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np
import numpy.typing as npt

from iaso import dlt

FloatArray = npt.NDArray[np.float64]


@dataclass
class Camera:
    """One calibrated camera.

    Attributes
    ----------
    name : str
    size : tuple of (width, height) in pixels
    matrix : ndarray of shape (3, 3)
        Intrinsic matrix K.
    distortions : ndarray of shape (D,)
        OpenCV distortion coefficients (k1, k2, p1, p2[, k3, ...]); D in 4, 5, 8, 12, 14.
    rotation : ndarray of shape (3,)
        Rodrigues vector, world to camera.
    translation : ndarray of shape (3,)
        Metres, world to camera.
    """

    name: str
    size: tuple[int, int]
    matrix: FloatArray
    distortions: FloatArray = field(default_factory=lambda: np.zeros(5))
    rotation: FloatArray = field(default_factory=lambda: np.zeros(3))
    translation: FloatArray = field(default_factory=lambda: np.zeros(3))
    _rotation: tuple[bytes, FloatArray] = field(default=(b"", np.eye(3)), init=False,
                                                repr=False, compare=False)

    def __post_init__(self) -> None:
        self.matrix = np.asarray(self.matrix, dtype=np.float64).reshape(3, 3)
        self.distortions = np.asarray(self.distortions, dtype=np.float64).reshape(-1)
        self.rotation = np.asarray(self.rotation, dtype=np.float64).reshape(3)
        self.translation = np.asarray(self.translation, dtype=np.float64).reshape(3)
        self.size = (int(self.size[0]), int(self.size[1]))

    @property
    def rotation_matrix(self) -> FloatArray:
        """R of shape (3, 3), world to camera (converted once per rotation: live
        triangulation asks for it several times a frame). OpenCV's Rodrigues formula, the
        same matrix as ``scipy.spatial.transform.Rotation.from_rotvec`` to 1e-14 at every
        angle (tests/iaso/test_rig.py), without importing scipy.spatial and scipy.sparse
        into a live take (0.7 s of CPU on the loaded development machine)."""
        key = self.rotation.tobytes()
        if self._rotation[0] != key:
            self._rotation = (key, cv2.Rodrigues(self.rotation)[0])
        return self._rotation[1].copy()

    @property
    def extrinsic(self) -> FloatArray:
        """[R | t] of shape (3, 4)."""
        return np.hstack([self.rotation_matrix, self.translation[:, None]])

    @property
    def projection(self) -> FloatArray:
        """K [R | t] of shape (3, 4), for undistorted pixel coordinates."""
        return self.matrix @ self.extrinsic

    @property
    def position(self) -> FloatArray:
        """Camera centre in world coordinates, shape (3,): ``-R^T t``."""
        return -self.rotation_matrix.T @ self.translation

    def undistort_points(self, points_2d: FloatArray) -> FloatArray:
        """Remove lens distortion; pixels in, undistorted pixels out.

        points_2d : ndarray of shape (..., 2); NaN stays NaN.
        """
        pts = np.asarray(points_2d, dtype=np.float64)
        flat = pts.reshape(-1, 2)
        out = np.full_like(flat, np.nan)
        ok = np.isfinite(flat).all(axis=1)
        if ok.any():
            und = cv2.undistortPointsIter(
                flat[ok].reshape(-1, 1, 2), self.matrix, self.distortions, None, self.matrix,
                (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 30, 1e-9),
            )
            out[ok] = und.reshape(-1, 2)
        return out.reshape(pts.shape)

    def project(self, points_3d: FloatArray) -> FloatArray:
        """Project world points through the full model (with distortion).

        points_3d : ndarray of shape (..., 3) -> ndarray of shape (..., 2); NaN stays NaN.
        """
        pts = np.asarray(points_3d, dtype=np.float64)
        flat = pts.reshape(-1, 3)
        out = np.full((flat.shape[0], 2), np.nan)
        ok = np.isfinite(flat).all(axis=1)
        if ok.any():
            proj, _ = cv2.projectPoints(
                flat[ok].reshape(-1, 1, 3), self.rotation, self.translation, self.matrix,
                self.distortions,
            )
            out[ok] = proj.reshape(-1, 2)
        return out.reshape(*pts.shape[:-1], 2)

    def depth(self, points_3d: FloatArray) -> FloatArray:
        """Z of world points in this camera's frame, shape (...,)."""
        pts = np.asarray(points_3d, dtype=np.float64)
        return pts @ self.rotation_matrix[2] + self.translation[2]


@dataclass
class Rig:
    """Cameras sharing one world frame.

    ``world_frame`` names the frame (``"qualisys"``, ``"floor board"``, ``"camera 0"``) and
    ``up_axis`` is the world axis pointing up (``"+z"`` when the floor is known).
    """

    cameras: list[Camera]
    world_frame: str = "unspecified"
    up_axis: str = "+z"
    metadata: dict[str, object] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.cameras)

    @property
    def names(self) -> list[str]:
        return [c.name for c in self.cameras]

    def subset(self, indices: list[int]) -> Rig:
        return Rig([self.cameras[i] for i in indices], self.world_frame, self.up_axis,
                   dict(self.metadata))

    def projections(self) -> FloatArray:
        """Projection matrices, shape (C, 3, 4)."""
        return np.stack([c.projection for c in self.cameras])

    def undistort(self, points_2d: FloatArray) -> FloatArray:
        """points_2d : ndarray of shape (C, ..., 2) -> undistorted, same shape."""
        pts = np.asarray(points_2d, dtype=np.float64)
        self._check_c(pts)
        return np.stack([c.undistort_points(p) for c, p in zip(self.cameras, pts, strict=True)])

    def project(self, points_3d: FloatArray) -> FloatArray:
        """points_3d : ndarray of shape (..., 3) -> ndarray of shape (C, ..., 2)."""
        return np.stack([c.project(points_3d) for c in self.cameras])

    def triangulate(
        self, points_2d: FloatArray, weights: FloatArray | None = None,
    ) -> FloatArray:
        """Undistort then DLT.

        points_2d : ndarray of shape (C, ..., 2), raw pixels, NaN where unseen.
        weights : ndarray of shape (C, ...), optional.
        Returns ndarray of shape (..., 3).
        """
        return dlt.triangulate(self.projections(), self.undistort(points_2d), weights)

    def reprojection_error(self, points_3d: FloatArray, points_2d: FloatArray) -> FloatArray:
        """Pixel distance between projected 3D points and observations.

        points_3d : ndarray of shape (..., 3); points_2d : ndarray of shape (C, ..., 2).
        Returns ndarray of shape (C, ...), NaN where either is missing.
        """
        proj = self.project(points_3d)
        pts = np.asarray(points_2d, dtype=np.float64)
        self._check_c(pts)
        return np.linalg.norm(proj - pts, axis=-1)

    def _check_c(self, pts: FloatArray) -> None:
        if pts.shape[0] != len(self.cameras) or pts.shape[-1] != 2:
            raise ValueError(
                f"points_2d must have shape (C={len(self.cameras)}, ..., 2), got {pts.shape}"
            )


def estimate_up_axis(cameras: list[Camera]) -> str:
    """The world axis (``"+z"``, ``"-y"``, ...) closest to the cameras' mean "up" (-y of each
    camera), for files that do not say which way is up."""
    up = np.mean([-c.rotation_matrix[1] for c in cameras], axis=0)
    axis = int(np.argmax(np.abs(up)))
    return ("+" if up[axis] > 0 else "-") + "xyz"[axis]
