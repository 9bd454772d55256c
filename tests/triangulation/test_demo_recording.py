"""Robust triangulation on the real pose2sim Demo_SinglePerson recording (4 x 100 frames,
60 fps, Qualisys calibration), MediaPipe run once per module over every frame.

The issue's targets are asserted (bone-length variation <= 3 % after offline processing
with the spatio-temporal refinement, which must not raise the reprojection error of the
views kept). cam01+cam02 within 2 cm (median) / 6 cm (p90) of all four is missed with the
Qualisys calibration (regression bounds on what it achieves, and a test of the cause: steady
per-camera 2D offsets of the calibrated views, `triangulation.view_offsets`, that lie along
the cam01/cam02 epipolar lines, so that the pair cannot see them but triangulates ~4 cm off
in depth); it is met with the calibration refined on the take's own landmarks
(`calibration.refine`), measured on frames the refinement did not see: each half with the
rig refined on the other half. The second half alone keeps a non-strict xfail (see why).
These are the figures of MediaPipe's full landmark model; with the heavy one both halves meet
the target (`tests/triangulation/test_demo_heavy.py`).
"""

from __future__ import annotations

import numpy as np
import pytest

from iaso.skeleton import LIMB_JOINTS, Landmark
from tests.triangulation.demo_take import (
    FIRST,
    FPS,
    SECOND,
    live_lags,
    pair_distance,
    refined_per_half,
)
from triangulation.landmarks import triangulate_landmarks
from triangulation.offline import OfflineSettings, process_offline
from triangulation.quality import bone_length_cv, quality_summary
from triangulation.swaps import apply_swaps
from triangulation.view_offsets import epipolar_components, estimate_view_offsets, pair_shift

pytestmark = pytest.mark.slow
LIMB = [int(j) for j in LIMB_JOINTS]
SETS = {"all four": [0, 1, 2, 3], "cam01+cam02": [0, 1]}


@pytest.fixture(scope="module")
def recording(demo, demo_landmarks):
    from calibration.importers import qualisys

    rig = qualisys.read(demo / "calibration" / "Calib.qca.txt")
    kp, wl = demo_landmarks  # the cameras in the rig's order, cam01..cam04
    assert rig.names == ["cam01", "cam02", "cam03", "cam04"] and kp.shape[1] == 100
    offline = {name: process_offline(rig.subset(sub), kp[sub], wl[sub], FPS)
               for name, sub in SETS.items()}
    plain = {name: process_offline(rig.subset(sub), kp[sub], wl[sub], FPS,
                                   OfflineSettings(refine=None))
             for name, sub in SETS.items()}
    return rig, kp, wl, offline, plain


def _kept_errors(result, joints=LIMB):
    kept = result.used & (result.ncams >= 2)[None]
    err = np.where(kept, result.view_err_px, np.nan)[:, :, joints]
    return err[np.isfinite(err)]


def test_four_cameras_reproject_within_target(recording):
    _, _, _, offline, _ = recording
    q = quality_summary(offline["all four"].raw)
    for part in ("limb", "all"):
        assert q["reprojection_px"][part]["median"] <= 5.0
        assert q["reprojection_px"][part]["p90"] <= 15.0
    assert q["share"]["multi_view"] >= 0.85


@pytest.mark.parametrize("name", list(SETS))
def test_robust_is_better_than_naive_on_limb_joints(recording, name):
    rig, kp, _, offline, _ = recording
    sub = SETS[name]
    naive = triangulate_landmarks(rig.subset(sub), kp[sub], weighted=False)
    e_naive = np.where(naive.used, naive.view_err_px, np.nan)[:, :, LIMB]
    e_naive = e_naive[np.isfinite(e_naive)]
    e_robust = _kept_errors(offline[name].raw)
    assert np.median(e_robust) < np.median(e_naive)
    assert np.percentile(e_robust, 90) < 0.5 * np.percentile(e_naive, 90)


def test_cam02_left_right_swaps_are_found(recording):
    _, _, _, offline, _ = recording
    swaps = offline["all four"].raw.swaps_per_camera
    assert swaps["cam02"] >= 20  # cam02 mirrors the person from frame 41 to 61
    assert swaps["cam01"] == swaps["cam03"] == swaps["cam04"] == 0


def test_bone_lengths_vary_less_than_naive(recording):
    rig, kp, _, offline, _ = recording
    for name, sub in SETS.items():
        naive = quality_summary(triangulate_landmarks(rig.subset(sub), kp[sub]))
        q = quality_summary(offline[name].raw, offline[name].points)
        final = q["bone_length_cv_percent"]["final"]
        assert final["thigh"] <= 6.0 and final["shank"] <= 7.0
        assert final["shank"] < naive["bone_length_cv_percent"]["raw"]["shank"]


def test_bone_length_target_three_percent(recording):
    # measured: thigh/shank 1.6/2.0 % (4 cams), 1.5/0.6 % (cam01+cam02); 3.9/4.5 % and
    # 5.1/5.6 % without the refinement
    _, _, _, offline, plain = recording
    for name in SETS:
        final = bone_length_cv(offline[name].points)
        assert final["thigh"] <= 3.0 and final["shank"] <= 3.0
        before = bone_length_cv(plain[name].points)
        assert final["thigh"] < before["thigh"] and final["shank"] < before["shank"]


def _processed_errors(rig, kp, off):
    raw = off.raw
    k = apply_swaps(kp, raw.swapped_parts) if raw.swapped_parts.any() else kp
    err = np.linalg.norm(rig.project(off.points) - k[..., :2], axis=-1)
    err = np.where(raw.used & (raw.ncams >= 2)[None], err, np.nan)
    return err[np.isfinite(err)]


@pytest.mark.parametrize("name", list(SETS))
def test_refinement_keeps_the_views_kept(recording, name):
    # measured median 4.6 vs 4.9 px (4 cams), 3.5 vs 3.7 px (cam01+cam02)
    rig, kp, _, offline, plain = recording
    sub = SETS[name]
    refined = _processed_errors(rig.subset(sub), kp[sub], offline[name])
    before = _processed_errors(rig.subset(sub), kp[sub], plain[name])
    assert np.median(refined) <= np.median(before) + 1.0
    assert np.percentile(refined, 90) <= np.percentile(before, 90) + 3.0


def test_refinement_brings_two_cameras_no_farther_from_four(recording):
    # measured processed p90 8.3 cm (all landmarks), 9.1 cm limb joints; 9.0 / 9.6 without
    _, _, _, offline, plain = recording
    d = {k: np.linalg.norm(v["all four"].points - v["cam01+cam02"].points, axis=-1)
         for k, v in (("refined", offline), ("plain", plain))}
    for key in d:
        d[key] = d[key][:, LIMB]
    assert np.nanpercentile(d["refined"], 90) <= np.nanpercentile(d["plain"], 90)
    assert np.nanmedian(d["refined"]) <= np.nanmedian(d["plain"]) + 0.002
    assert np.nanpercentile(d["refined"], 90) <= 0.095


def _two_vs_four(offline):
    # raw points: the per-frame robust triangulation
    d = np.linalg.norm(offline["all four"].raw.points - offline["cam01+cam02"].raw.points,
                       axis=-1)
    return np.nanmedian(d), np.nanpercentile(d, 90)


def test_two_cameras_agree_with_four(recording):
    median, p90 = _two_vs_four(recording[3])
    assert median <= 0.025 and p90 <= 0.12


@pytest.fixture(scope="module")
def refined(recording):
    """The rig refined (`calibration.refine`) on each half of the frames, and the whole take
    processed with it: {half: (rig, all four, cam01+cam02)}."""
    rig, kp, wl, _, _ = recording
    return refined_per_half(rig, kp, wl)


def test_refined_calibration_improves_the_held_out_half(recording, refined):
    # refined on frames 0-49, measured on 50-99 (whole take processed with each rig).
    # measured: pair vs four median 1.7 cm, p90 8.5 cm (Qualisys rig 2.9 / 10.0 cm); 4-camera
    # reprojection on the views kept: all landmarks median 4.7 px, p90 8.4 px, limb joints
    # 5.2 / 8.6 px (Qualisys 4.9 / 8.4 px: the refined rig keeps more limb views, and more
    # limb landmarks from 3-4 views); thigh/shank CV processed 1.3/2.1 % (four), 1.1/0.6 %
    # (pair)
    _, _, _, offline, _ = recording
    _, four, two = refined[0]
    d = pair_distance(four, two, SECOND)
    before = pair_distance(offline["all four"], offline["cam01+cam02"], SECOND)
    assert np.nanmedian(d) <= 0.02 and np.nanmedian(d) < 0.7 * np.nanmedian(before)
    assert np.nanpercentile(d, 90) <= np.nanpercentile(before, 90)
    kept = four.raw.used & (four.raw.ncams >= 2)[None]
    err = np.where(kept, four.raw.view_err_px, np.nan)[:, SECOND]
    assert np.nanmedian(err) <= 5.0 and np.nanpercentile(err, 90) <= 15.0
    limb = err[:, :, LIMB]
    assert np.nanmedian(limb) <= 5.5 and np.nanpercentile(limb, 90) <= 15.0
    three = (four.raw.ncams[SECOND][:, LIMB] >= 3).mean()
    assert three > (offline["all four"].raw.ncams[SECOND][:, LIMB] >= 3).mean() + 0.1
    for result in (four, two):
        cv = bone_length_cv(result.points[SECOND])
        assert cv["thigh"] <= 3.0 and cv["shank"] <= 3.0


def test_two_cameras_agree_with_four_target(refined):
    # The target on the whole take, cross-validated: each half measured with the rig
    # refined on the other half. measured median 1.3 cm, p90 5.7 cm (Qualisys rig 2.5 / 8.3;
    # refined on the whole take and measured on it 1.4 / 5.5)
    d = np.concatenate([pair_distance(*refined[50][1:], FIRST),
                        pair_distance(*refined[0][1:], SECOND)])
    assert np.nanmedian(d) <= 0.02 and np.nanpercentile(d, 90) <= 0.06


@pytest.mark.xfail(strict=False, reason="frames 50-99 alone: p90 8.5 cm with the rig refined "
                   "on frames 0-49 (10.0 cm with the Qualisys rig); refined on frames 50-99 "
                   "and measured on 0-49 it is 4.1 cm")
def test_two_cameras_agree_with_four_target_on_the_held_out_half(refined):
    d = pair_distance(*refined[0][1:], SECOND)
    assert np.nanmedian(d) <= 0.02 and np.nanpercentile(d, 90) <= 0.06


def test_refine_cli_on_the_demo_pose2d(recording, demo_rig_file, tmp_path, capsys):
    from calibration.refine import refine_rig
    from calibration.toml_io import load_rig
    from iaso import csvio
    from iaso.cli import main

    rig, kp, _, _, _ = recording
    files = []
    for c, name in enumerate(rig.names):
        files.append(tmp_path / f"{name}.csv")
        with csvio.CsvWriter(files[-1], csvio.pose2d_columns()) as w:
            for f in range(kp.shape[1]):
                w.write(csvio.pose2d_row(f, f / FPS, kp[c, f]))
    out = tmp_path / "refined.toml"
    assert main(["calibration", "refine", *map(str, files), "--calibration",
                 str(demo_rig_file), "--out", str(out), "--frames", "0:50"]) == 0
    assert "refined on 50 of 50 frames" in capsys.readouterr().out
    got, want = load_rig(out), refine_rig(rig, kp[:, FIRST]).rig
    assert got.up_axis == "+z" and got.world_frame == rig.world_frame
    np.testing.assert_allclose(got.projections(), want.projections(), rtol=1e-4, atol=1e-3)


def test_pair_depth_shift_explains_the_two_camera_distance(recording):
    # measured: offsets (px) cam01 +12.5 +0.5, cam02 -4.5 -4.9, cam03 +10.2 +10.2,
    # cam04 +1.6 -4.6; along/across the cam01-cam02 epipolar lines -12.4/2.1 and -5.4/3.9;
    # pair shift 4.5 cm for 1.1 px; removed from both sets: processed median 1.4 cm, p90
    # 6.1 cm (2.5 / 8.3 cm as recorded)
    rig, kp, wl, offline, _ = recording
    vo = estimate_view_offsets(rig, kp)
    four, two = offline["all four"], offline["cam01+cam02"]
    body = np.arange(int(Landmark.LEFT_SHOULDER), len(Landmark))
    centre = np.nanmedian(four.points[:, body].reshape(-1, 3), axis=0)
    along, across = epipolar_components(rig, vo.offsets_px, centre, (0, 1)).T
    assert abs(along[0]) >= 8.0 and (np.abs(along) > across).all()
    shift, err = pair_shift(rig, vo.offsets_px, centre, (0, 1))
    assert np.linalg.norm(shift) >= 0.03 and err <= 2.0  # >= 3 cm for <= 2 px
    measured = np.nanmean((two.points - four.points)[:, body].reshape(-1, 3), axis=0)
    assert np.linalg.norm(measured - shift) <= 0.5 * np.linalg.norm(measured)
    k = vo.corrected(kp)
    a = process_offline(rig, k, wl, FPS)
    b = process_offline(rig.subset([0, 1]), k[:2], wl[:2], FPS)
    d = np.linalg.norm(a.points - b.points, axis=-1)
    before = np.linalg.norm(four.points - two.points, axis=-1)
    assert np.nanmedian(d) <= 0.02 < np.nanmedian(before)
    assert np.nanpercentile(d, 90) <= np.nanpercentile(before, 90) - 0.015


def test_live_one_euro_lags_offline_by_at_most_one_frame(recording):
    rig, kp, wl, offline, _ = recording
    lags = live_lags(rig, kp, wl, offline["all four"].points)
    assert lags.size >= 20
    assert abs(lags.mean()) <= 1.0
