"""The single-camera take live: one instant at a time, causally."""

from __future__ import annotations

import numpy as np
import pytest

from iaso.errors import UsageError
from iaso.rig import Camera
from iaso.skeleton import Landmark
from monocular.camera import MonoCamera
from monocular.live import LiveMonocular, LiveSettings, fit_frame
from monocular.skeleton_fit import FIT_BONES, FIT_LANDMARKS, FitSettings, rays
from tests.monocular.synthetic import camera, in_camera, observe, skeleton, walk

FPS = 30.0
HIPS = [Landmark.LEFT_HIP, Landmark.RIGHT_HIP]


def _run(depth_noise_m=0.0):
    cam = camera(height_m=1.1, pitch_deg=15.0, roll_deg=4.0)
    room = skeleton(walk(seconds=8.0, fps=FPS))
    kp, wl = observe(cam, room, depth_noise_m=depth_noise_m, pixel_noise=0.5 * (
        depth_noise_m > 0))
    live = LiveMonocular(MonoCamera(Camera(cam.name, cam.size, cam.matrix), "synthetic",
                                    False))
    out = np.stack([live.update(f / FPS, kp[f], wl[f]) for f in range(len(kp))])
    return live, room, out


def test_an_exact_take_live_ends_on_the_fitted_floor_where_the_person_was():
    live, room, out = _run()
    assert not live.provisional and live.floor_fits >= 3
    assert live.floor.camera_height_m == pytest.approx(1.1 - 0.03, abs=0.03)
    late = slice(len(out) // 2, None)  # after the floor has been fitted a few times
    offset = 1.1 - live.floor.camera_height_m
    err = np.linalg.norm(out[late] - (room[late] - [0.0, 0.0, offset]), axis=-1)
    assert np.nanmedian(err) < 0.04  # the floor as known at each instant
    assert "floor estimated live" in live.world_frame


def test_the_live_pelvis_follows_the_walk_with_mediapipe_s_noise():
    _, room, out = _run(depth_noise_m=0.04)
    late = slice(len(out) // 2, None)
    pelvis, truth = out[late][:, HIPS].mean(1), room[late][:, HIPS].mean(1)
    assert np.median(np.abs(pelvis[:, 2] - truth[:, 2])) < 0.08
    step = np.linalg.norm(np.diff(pelvis[:, :2], axis=0), axis=1)
    assert np.median(step) == pytest.approx(np.median(np.linalg.norm(np.diff(
        truth[:, :2], axis=0), axis=1)), rel=0.5)


def test_one_instant_s_fit_keeps_exact_landmarks():
    cam = camera()
    room = skeleton(walk(fps=FPS))[:3]
    Xc = in_camera(cam, room)
    fit = [int(j) for j in FIT_LANDMARKS]
    a = [int(x) for x, _ in FIT_BONES]
    b = [int(y) for _, y in FIT_BONES]
    r = rays(cam.project(room)[2], cam.matrix)
    got = fit_frame(r[fit, :2], np.ones(len(fit)), Xc[2, fit], float(Xc[2, HIPS, 2].mean()),
                    np.linalg.norm(Xc[2, a] - Xc[2, b], axis=-1), None, 1 / FPS,
                    FitSettings())
    np.testing.assert_allclose(got, Xc[2, fit], atol=1e-6)


def test_an_instant_without_the_person_gives_nan():
    cam = camera()
    live = LiveMonocular(MonoCamera(Camera(cam.name, cam.size, cam.matrix), "s", False))
    got = live.update(0.0, np.full((33, 3), np.nan), np.full((33, 3), np.nan))
    assert got.shape == (33, 3) and np.isnan(got).all()


def test_bad_live_settings_are_refused():
    with pytest.raises(UsageError, match="refit_s must be positive"):
        LiveSettings(refit_s=0.0)


def test_the_person_s_height_scales_the_live_skeleton_to_the_person_s_depth():
    """MediaPipe's skeleton 8 % small (a person taller than average): live, one camera places
    the person 8 % too close; with the measured height (`LiveSettings.subject_height_m`) the
    pelvis is where it was from the first second on."""
    from monocular.stature import skeleton_stature_m

    cam = camera(height_m=1.1, pitch_deg=15.0, roll_deg=4.0)
    room = skeleton(walk(seconds=8.0, fps=FPS))
    kp, wl = observe(cam, room)
    mono = MonoCamera(Camera(cam.name, cam.size, cam.matrix), "synthetic", False)
    truth = np.linalg.norm(room[:, HIPS].mean(1)[:, :2], axis=-1)  # from below the camera
    for settings, ratio in ((LiveSettings(), 0.92),
                            (LiveSettings(subject_height_m=skeleton_stature_m(room)), 1.0)):
        live = LiveMonocular(mono, settings)
        out = np.stack([live.update(f / FPS, kp[f], 0.92 * wl[f]) for f in range(len(kp))])
        late = slice(round(FPS), None)
        got = np.linalg.norm(out[late][:, HIPS].mean(1)[:, :2], axis=-1)
        assert np.nanmedian(got / truth[late]) == pytest.approx(ratio, abs=0.02)
    assert live.summary()["height_scale"] == pytest.approx(1 / 0.92, abs=1e-3)
    with pytest.raises(UsageError, match=r"subject_height_m: a person's height in metres"):
        LiveSettings(subject_height_m=172.0)


def test_a_live_take_fits_the_floor_beside_it_and_uses_each_floor_one_instant_later():
    """``background`` (a live take): each floor fit runs on a thread, so the take's thread
    never waits for one; taken up when done, here at the next instant (the fit awaited after
    every instant): the same floors as fitting at once, each from one instant later."""
    cam = camera(height_m=1.1, pitch_deg=15.0, roll_deg=4.0)
    room = skeleton(walk(seconds=8.0, fps=FPS))
    kp, wl = observe(cam, room)
    mono = MonoCamera(Camera(cam.name, cam.size, cam.matrix), "synthetic", False)
    at_once, beside = LiveMonocular(mono), LiveMonocular(mono, background=True)
    out, later, floors = [], [], []
    for f in range(len(kp)):
        out.append(at_once.update(f / FPS, kp[f], wl[f]))
        later.append(beside.update(f / FPS, kp[f], wl[f]))
        floors.append(at_once.floor)
        beside.finish_fit()
    out, later = np.stack(out), np.stack(later)
    changed = np.flatnonzero([a is not b for a, b in zip(floors[1:], floors[:-1],
                                                          strict=True)]) + 1
    assert len(changed) >= 3
    same = np.setdiff1d(np.arange(len(kp)), changed)
    np.testing.assert_allclose(later[same], out[same], atol=1e-9)
    assert not np.allclose(later[changed], out[changed])
    assert beside.summary()["floor_fits"] == at_once.floor_fits
    assert beside.floor.camera_height_m == pytest.approx(at_once.floor.camera_height_m)
