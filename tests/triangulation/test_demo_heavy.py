"""The issue's targets on the pose2sim Demo_SinglePerson recording with MediaPipe's heavy
landmark model (`capture.pose_models`, installed by ``make models``), as ``iaso process
--pose-model heavy`` runs it.

With the heavy model every target is met once the Qualisys calibration is refined on the
take's own landmarks, measured on frames the refinement did not see (each half with the rig
refined on the other half, both halves separately). With the Qualisys calibration as it is,
cam01+cam02 is within 2 cm of all four (median) but its p90 stays above 6 cm: the steady
per-camera 2D offsets of `tests/triangulation/test_demo_recording.py` remain.
"""

from __future__ import annotations

import numpy as np
import pytest

from iaso.skeleton import LIMB_JOINTS
from tests.triangulation.demo_take import (
    FIRST,
    FPS,
    SECOND,
    live_lags,
    pair_distance,
    refined_per_half,
)
from triangulation.offline import process_offline
from triangulation.quality import bone_length_cv

pytestmark = pytest.mark.slow
LIMB = [int(j) for j in LIMB_JOINTS]


@pytest.fixture(scope="module")
def heavy(demo, demo_landmarks_heavy):
    """(rig, keypoints, world, {set: processed with the Qualisys rig})."""
    from calibration.importers import qualisys

    rig = qualisys.read(demo / "calibration" / "Calib.qca.txt")
    kp, wl = demo_landmarks_heavy
    assert kp.shape[:2] == (4, 100) and np.isfinite(kp[..., 0]).mean() > 0.99
    offline = {"four": process_offline(rig, kp, wl, FPS),
               "pair": process_offline(rig.subset([0, 1]), kp[:2], wl[:2], FPS)}
    return rig, kp, wl, offline


def test_four_cameras_reproject_within_target(heavy):
    # measured: views kept, all landmarks median 4.5 px, p90 8.3 px; limb joints 4.7 / 8.5
    four = heavy[3]["four"].raw
    err = np.where(four.used & (four.ncams >= 2)[None], four.view_err_px, np.nan)
    for e in (err, err[:, :, LIMB]):
        assert np.nanmedian(e) <= 5.0 and np.nanpercentile(e, 90) <= 15.0
    assert (four.ncams >= 2).mean() >= 0.95


def test_bone_lengths_within_target_and_raw_reported(heavy):
    # measured processed: four thigh 1.4 %, shank 2.6 %; pair 1.0 / 0.6 % (raw 4.0 / 6.7 %
    # and 3.8 / 16.3 %)
    for result in heavy[3].values():
        final, raw = bone_length_cv(result.points), bone_length_cv(result.raw.points)
        assert final["thigh"] <= 3.0 and final["shank"] <= 3.0
        assert final["shank"] < raw["shank"]


def test_pair_with_the_qualisys_rig(demo_landmarks, heavy):
    # measured processed: median 1.6 cm, p90 7.1 cm (the full model: 2.5 / 8.3 cm)
    rig, _, _, offline = heavy
    d = pair_distance(offline["four"], offline["pair"])
    assert np.nanmedian(d) <= 0.02 and np.nanpercentile(d, 90) <= 0.08
    kp, wl = demo_landmarks
    full = pair_distance(process_offline(rig, kp, wl, FPS),
                     process_offline(rig.subset([0, 1]), kp[:2], wl[:2], FPS))
    assert np.nanmedian(d) < np.nanmedian(full) - 0.005
    assert np.nanpercentile(d, 90) < np.nanpercentile(full, 90)


@pytest.fixture(scope="module")
def refined(heavy):
    """{half the rig was refined on: (rig, four, pair) of the whole take processed with it}."""
    rig, kp, wl, _ = heavy
    return refined_per_half(rig, kp, wl)


@pytest.mark.parametrize(("refined_on", "measured_on"), [(0, SECOND), (50, FIRST)])
def test_pair_within_target_on_frames_the_refinement_did_not_see(refined, refined_on,
                                                                measured_on):
    # measured: refined on 0-49, scored on 50-99: median 0.9 cm, p90 3.0 cm; the other way
    # 1.1 / 3.4 cm (the full model: 1.7 / 8.5 and 1.1 / 4.1 cm)
    _, four, two = refined[refined_on]
    d = pair_distance(four, two, measured_on)
    assert np.nanmedian(d) <= 0.02 and np.nanpercentile(d, 90) <= 0.06
    for result in (four, two):
        cv = bone_length_cv(result.points[measured_on])
        assert cv["thigh"] <= 3.0 and cv["shank"] <= 3.0


def test_live_one_euro_lags_offline_by_at_most_one_frame(heavy):
    # measured mean 0.64 frames over 54 moving trajectories
    rig, kp, wl, offline = heavy
    lags = live_lags(rig, kp, wl, offline["four"].points)
    assert lags.size >= 20 and abs(lags.mean()) <= 1.0
