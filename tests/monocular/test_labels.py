"""Left and right put back where MediaPipe took the person's front for their back."""

from __future__ import annotations

import numpy as np

from iaso.skeleton import MIRROR_PERMUTATION
from monocular.labels import LiveLabels, heading_deg, mirror, mirrored_frames
from tests.monocular.synthetic import camera, observe, skeleton, walk


def _flipped_take():
    cam = camera()
    room = skeleton(walk(fps=30.0, heading_deg=70.0))  # turned a little from the camera
    kp, wl = observe(cam, room)
    bad = np.zeros(len(kp), dtype=bool)
    bad[40:65] = bad[100:104] = True
    return kp, wl, mirror(kp, bad), mirror(wl, bad), bad


def test_a_mirrored_frame_turns_the_heading_by_half_a_circle():
    _kp, wl, _, wl_bad, bad = _flipped_take()
    d = (heading_deg(wl_bad) - heading_deg(wl) + 180) % 360 - 180
    np.testing.assert_allclose(np.abs(d[bad]), 180.0, atol=1e-6)
    np.testing.assert_allclose(d[~bad], 0.0, atol=1e-9)


def test_runs_of_mirrored_frames_are_found_and_put_back():
    kp, wl, kp_bad, wl_bad, bad = _flipped_take()
    found = mirrored_frames(wl_bad)
    np.testing.assert_array_equal(found, bad)
    np.testing.assert_allclose(mirror(kp_bad, found), kp)
    assert not mirrored_frames(wl).any()  # MediaPipe's own labels where nothing jumps


def test_a_gap_without_the_person_starts_a_new_run():
    _, _wl, _, wl_bad, bad = _flipped_take()
    wl_bad[30:35] = np.nan
    np.testing.assert_array_equal(mirrored_frames(wl_bad)[35:], bad[35:])


def test_live_labels_toggle_where_the_heading_jumps():
    kp, wl, kp_bad, wl_bad, _bad = _flipped_take()
    live = LiveLabels()
    got = np.stack([live.update(kp_bad[f], wl_bad[f])[1] for f in range(len(kp))])
    np.testing.assert_allclose(got, wl)
    assert MIRROR_PERMUTATION[23] == 24
