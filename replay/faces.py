"""Where a camera's frames show the tracked person's face, and how it is hidden.

A face box comes from the face landmarks of ``pose2d_camN.csv`` (MediaPipe 0-10: nose, eyes,
ears, mouth corners), padded by the head's size: the largest of the ear-to-ear distance, 2.3x
the distance between the eyes, 1.25x a nose-to-ear distance (a face in profile), 0.4x the
shoulder width and 0.3x the shoulder-to-hip length (a face seen from behind, turned or with
one landmark only), which are the ratios of an adult head (bitragion breadth ~14.5 cm, pupils
~6.3 cm apart, nose tip to tragus ~11.5 cm, shoulders ~36 cm apart and ~50 cm above the hips
in MediaPipe's landmarks). Every one of them shrinks when seen at an angle, so the box reaches
`HEAD_HALF` of that size either side of the face landmarks' centre (~19 cm for a face seen
square on, against a head's half height of ~12 cm): on the pose2sim demo's turned, leaning
head the face landmarks put the head at 57 px, where it measures ~130 px with the cap (the
torso says 89). A frame's box is also stretched over its neighbours' (±1 frame), for a head
moving between frames.

Frames without face landmarks are handled conservatively (`FaceTrack.box`):

- between two frames with a face less than `BRIDGE_S` apart: one box spanning both (the face
  went from one to the other);
- less than `HOLD_S` from a frame with a face on one side only: that box, grown by
  `GROW_PER_S` of its size per second away from it;
- otherwise nothing says where the face is, so the **whole frame** is hidden.

Hiding (`hide`): the box is pixelated to `BLOCKS` blocks across its shorter side (each block
one mean colour, about 5 cm of face: eyes, nose and mouth merge) and Gaussian-blurred by half
a block, which leaves nothing of the face's detail to sharpen back. Only the person MediaPipe
tracks is found: other people in view (staff, visitors) are not hidden.

Pure numpy and OpenCV image maths: no files.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from iaso.skeleton import Landmark

#: The face landmarks (MediaPipe 0-10).
FACE = tuple(range(Landmark.NOSE, Landmark.MOUTH_RIGHT + 1))
EYES_TO_HEAD = 2.3
NOSE_EAR_TO_HEAD = 1.25
SHOULDERS_TO_HEAD = 0.4
TORSO_TO_HEAD = 0.3
#: Half the box's side, in head sizes (the head's breadth).
HEAD_HALF = 1.25
MIN_HALF_PX = 12.0
#: Longest gap between two frames with a face that one spanning box bridges, seconds.
BRIDGE_S = 1.0
#: Longest time a face box is held past the last (or before the first) frame with a face.
HOLD_S = 0.5
#: Growth of a held box's half side per second, in half sides.
GROW_PER_S = 4.0
#: Blocks across the shorter side of a face box (and across the shorter side of a frame
#: hidden whole, `FRAME_BLOCKS`).
BLOCKS = 6
FRAME_BLOCKS = 24

FloatArray = npt.NDArray[np.float64]


def head_size_px(keypoints: npt.ArrayLike) -> FloatArray:
    """The head's breadth in pixels, from whichever face and shoulder landmarks are known.

    Parameters
    ----------
    keypoints : array of shape (N, 33, 2 or 3)
        x, y pixels (a third column, visibility, is ignored); NaN where missing.

    Returns
    -------
    size : ndarray of shape (N,)
        NaN where no pair of landmarks gives a size.
    """
    xy = np.asarray(keypoints, dtype=np.float64)[..., :2]
    lm = Landmark

    def dist(a: Landmark, b: Landmark) -> FloatArray:
        return np.linalg.norm(xy[:, a] - xy[:, b], axis=-1)

    candidates = np.stack([
        dist(lm.LEFT_EAR, lm.RIGHT_EAR),
        EYES_TO_HEAD * dist(lm.LEFT_EYE, lm.RIGHT_EYE),
        NOSE_EAR_TO_HEAD * dist(lm.NOSE, lm.LEFT_EAR),
        NOSE_EAR_TO_HEAD * dist(lm.NOSE, lm.RIGHT_EAR),
        SHOULDERS_TO_HEAD * dist(lm.LEFT_SHOULDER, lm.RIGHT_SHOULDER),
        TORSO_TO_HEAD * dist(lm.LEFT_SHOULDER, lm.LEFT_HIP),
        TORSO_TO_HEAD * dist(lm.RIGHT_SHOULDER, lm.RIGHT_HIP),
    ], axis=1)
    size = np.full(len(xy), np.nan)
    known = np.isfinite(candidates).any(axis=1)
    size[known] = np.nanmax(candidates[known], axis=1)
    return size


def face_boxes(keypoints: npt.ArrayLike) -> FloatArray:
    """Each row's face box ``x0, y0, x1, y1`` (pixels), padded by the head's size.

    Parameters
    ----------
    keypoints : array of shape (N, 33, 2 or 3)

    Returns
    -------
    boxes : ndarray of shape (N, 4)
        NaN where no face landmark is known, or no head size (a lone face landmark and no
        shoulders).
    """
    xy = np.asarray(keypoints, dtype=np.float64)[..., :2]
    face = xy[:, list(FACE)]  # (N, 11, 2)
    seen = np.isfinite(face).all(axis=-1).any(axis=1)
    boxes = np.full((len(xy), 4), np.nan)
    if not seen.any():
        return boxes
    lo = np.nanmin(face[seen], axis=1)
    hi = np.nanmax(face[seen], axis=1)
    centre = (lo + hi) / 2
    half = np.maximum(HEAD_HALF * head_size_px(xy[seen]), MIN_HALF_PX)
    half = np.maximum(half, np.max(hi - lo, axis=1) / 2 + MIN_HALF_PX)  # every point inside
    boxes[seen] = np.column_stack([centre - half[:, None], centre + half[:, None]])
    boxes[~np.isfinite(boxes).all(axis=1)] = np.nan
    return boxes


@dataclass(frozen=True)
class FaceTrack:
    """The face boxes of one camera's rows, to ask frame by frame.

    frames : ndarray of shape (N,), int
        The rows' frame indices in the video (increasing).
    boxes : ndarray of shape (N, 4)
        `face_boxes` of the rows (NaN: no face in that row).
    fps : float
        The video's frame rate (frame gaps to seconds).
    """

    frames: npt.NDArray[np.int64]
    boxes: FloatArray
    fps: float

    @classmethod
    def from_keypoints(cls, frames: npt.ArrayLike, keypoints: npt.ArrayLike,
                       fps: float) -> FaceTrack:
        frames = np.asarray(frames, dtype=np.int64)
        boxes = face_boxes(keypoints)
        order = np.argsort(frames, kind="stable")
        frames, boxes = frames[order], boxes[order]
        known = np.isfinite(boxes).all(axis=1)
        return cls(frames[known], _stretched(frames[known], boxes[known]), float(fps))

    def box(self, frame: int) -> tuple[FloatArray | None, str]:
        """(box ``x0, y0, x1, y1`` or None for the whole frame, how it was found: ``"face"``,
        ``"bridged"``, ``"held"`` or ``"unknown"``) for video frame ``frame``."""
        k = int(np.searchsorted(self.frames, frame))
        if k < len(self.frames) and self.frames[k] == frame:
            return self.boxes[k], "face"
        before = k - 1 if k > 0 else None
        after = k if k < len(self.frames) else None
        gap_b = (frame - self.frames[before]) / self.fps if before is not None else math.inf
        gap_a = (self.frames[after] - frame) / self.fps if after is not None else math.inf
        if before is not None and after is not None and gap_a + gap_b <= BRIDGE_S:
            a, b = self.boxes[before], self.boxes[after]
            return np.concatenate([np.minimum(a[:2], b[:2]), np.maximum(a[2:], b[2:])]), \
                "bridged"
        gap, near = min((gap_b, before), (gap_a, after), key=lambda g: g[0])
        if near is None or gap > HOLD_S:
            return None, "unknown"
        b = self.boxes[near]
        centre, half = (b[:2] + b[2:]) / 2, (b[2:] - b[:2]) / 2 * (1 + GROW_PER_S * gap)
        return np.concatenate([centre - half, centre + half]), "held"


def _stretched(frames: npt.NDArray[np.int64], boxes: FloatArray) -> FloatArray:
    """Each box stretched over those of the rows one frame before and after it."""
    out = boxes.copy()
    for step in (1, -1):
        nb = np.roll(boxes, step, axis=0)
        adjacent = np.abs(frames - np.roll(frames, step)) == 1
        out[adjacent, :2] = np.minimum(out[adjacent, :2], nb[adjacent, :2])
        out[adjacent, 2:] = np.maximum(out[adjacent, 2:], nb[adjacent, 2:])
    return out


def pixel_box(box: npt.ArrayLike, size: tuple[int, int]) -> tuple[int, int, int, int] | None:
    """``box`` as whole pixels inside an image of ``size`` (width, height), outward-rounded;
    None when it lies outside the image."""
    w, h = size
    x0, y0, x1, y1 = np.asarray(box, dtype=np.float64)
    x0, y0 = max(0, math.floor(x0)), max(0, math.floor(y0))
    x1, y1 = min(w, math.ceil(x1)), min(h, math.ceil(y1))
    return (x0, y0, x1, y1) if x1 > x0 and y1 > y0 else None


def hide(image: npt.NDArray[np.uint8], box: npt.ArrayLike | None) -> npt.NDArray[np.uint8]:
    """A copy of ``image`` (H, W, 3) with ``box`` (None: the whole frame) pixelated and
    blurred (module docstring); pixels outside the box are unchanged."""
    import cv2

    out = np.array(image, copy=True)
    h, w = out.shape[:2]
    if box is None:
        region, blocks = (0, 0, w, h), FRAME_BLOCKS
    else:
        region, blocks = pixel_box(box, (w, h)), BLOCKS
        if region is None:
            return out
    x0, y0, x1, y1 = region
    patch = out[y0:y1, x0:x1]
    ph, pw = patch.shape[:2]
    block = max(2.0, min(ph, pw) / blocks)
    small = cv2.resize(patch, (max(1, round(pw / block)), max(1, round(ph / block))),
                       interpolation=cv2.INTER_AREA)
    coarse = cv2.resize(small, (pw, ph), interpolation=cv2.INTER_NEAREST)
    out[y0:y1, x0:x1] = cv2.GaussianBlur(coarse, (0, 0), sigmaX=block / 2)
    return out
