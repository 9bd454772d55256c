"""Face boxes from 2D landmarks, frames without them, and how a box is hidden
(`replay.faces`), on heads of known size."""

from __future__ import annotations

import numpy as np
import pytest

from iaso.skeleton import N_LANDMARKS, Landmark
from replay.faces import BLOCKS, HEAD_HALF, HOLD_S, FaceTrack, face_boxes, head_size_px, hide

L = Landmark


def head(cx: float, cy: float, ears_px: float) -> np.ndarray:
    """(33, 3) keypoints of a face seen square on: ears ``ears_px`` apart around (cx, cy),
    eyes 1/2.3 of that, nose and mouth below, no body."""
    kp = np.full((N_LANDMARKS, 3), np.nan)
    e = ears_px / 2
    eye = ears_px / 2.3 / 2
    pts = {L.NOSE: (0, 0.1 * e), L.LEFT_EYE: (eye, -0.2 * e), L.RIGHT_EYE: (-eye, -0.2 * e),
           L.LEFT_EYE_INNER: (0.6 * eye, -0.2 * e), L.RIGHT_EYE_INNER: (-0.6 * eye, -0.2 * e),
           L.LEFT_EYE_OUTER: (1.3 * eye, -0.2 * e), L.RIGHT_EYE_OUTER: (-1.3 * eye, -0.2 * e),
           L.LEFT_EAR: (e, 0), L.RIGHT_EAR: (-e, 0), L.MOUTH_LEFT: (0.3 * e, 0.4 * e),
           L.MOUTH_RIGHT: (-0.3 * e, 0.4 * e)}
    for lm, (dx, dy) in pts.items():
        kp[lm] = (cx + dx, cy + dy, 0.99)
    return kp


def test_a_face_seen_square_on_gets_a_box_of_its_head_size():
    kp = head(300, 200, 60)[None]
    assert head_size_px(kp)[0] == pytest.approx(60)
    x0, y0, x1, y1 = face_boxes(kp)[0]
    assert x1 - x0 == pytest.approx(2 * HEAD_HALF * 60) == y1 - y0
    assert ((x0 + x1) / 2, (y0 + y1) / 2) == pytest.approx((300, 200 + 0.1 * 30))


def test_a_turned_face_is_sized_by_its_body_and_a_lone_landmark_without_one_is_no_box():
    kp = np.full((2, N_LANDMARKS, 3), np.nan)
    kp[:, L.NOSE] = (100, 100, 0.5)
    kp[0, L.LEFT_SHOULDER], kp[0, L.RIGHT_SHOULDER] = (40, 180, 1), (160, 180, 1)
    kp[0, L.LEFT_HIP], kp[0, L.RIGHT_HIP] = (60, 500, 1), (140, 500, 1)
    size = head_size_px(kp)
    assert size[0] == pytest.approx(0.3 * np.hypot(20, 320))  # the torso: longer than 0.4x120
    boxes = face_boxes(kp)
    assert np.isfinite(boxes[0]).all() and np.isnan(boxes[1]).all()


def _track(frames, fps=30.0):
    kp = np.stack([head(100 + 10 * f, 100, 40) for f in frames])
    return FaceTrack.from_keypoints(frames, kp, fps)


def test_frames_without_a_face_get_a_neighbours_box_or_are_hidden_whole():
    fps = 30.0
    track = _track([10, 11, 30], fps)  # 12..29 missing (0.6 s), nothing before 10
    box, how = track.box(11)
    assert how == "face"
    single = face_boxes(head(210, 100, 40)[None])[0]
    # stretched over frame 10's box, the next frame's (12) is not a row
    assert box[0] == pytest.approx(single[0] - 10) and box[2] == pytest.approx(single[2])
    box, how = track.box(20)
    assert how == "bridged"
    assert box[0] <= track.boxes[1][0] and box[2] >= track.boxes[2][2]  # spans both ends
    held_box, how = track.box(5)  # 5 frames before the first face
    assert how == "held"
    grown = (held_box[2] - held_box[0]) / (track.boxes[0][2] - track.boxes[0][0])
    assert grown == pytest.approx(1 + 4.0 * 5 / fps)
    frames_before = int(HOLD_S * fps) + 1
    assert track.box(10 - frames_before) == (None, "unknown")
    assert track.box(31 + int(HOLD_S * fps))[1] == "unknown"
    far = FaceTrack.from_keypoints([0, 100], np.stack([head(50, 50, 40)] * 2), fps)
    assert far.box(50) == (None, "unknown")  # 3.3 s between faces: nothing bridges it
    assert FaceTrack.from_keypoints([], np.zeros((0, 33, 3)), fps).box(0) == (None, "unknown")


def test_hiding_a_box_leaves_every_other_pixel_unchanged():
    rng = np.random.default_rng(1)
    image = rng.integers(0, 256, (240, 320, 3), dtype=np.uint8)
    out = hide(image, np.array([100.2, 50.7, 160.0, 110.0]))
    outside = np.ones((240, 320), bool)
    outside[50:110, 100:160] = False
    assert np.array_equal(out[outside], image[outside])
    inside = out[50:110, 100:160].astype(float)
    assert np.abs(inside - image[50:110, 100:160]).mean() > 40  # noise -> its mean colour
    # what is left varies as slowly as the blocks: nothing finer than a block survives
    assert np.abs(np.diff(inside, axis=1)).mean() < 255 / BLOCKS / 4
    assert np.array_equal(hide(image, np.array([400.0, 400, 500, 500])), image)  # outside
    whole = hide(image, None)
    assert np.abs(whole.astype(float) - image).mean() > 40
