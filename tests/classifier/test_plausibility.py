"""The glitch hold: poses a body cannot take, or reach in one frame, never switch the label."""

from __future__ import annotations

import numpy as np

from classifier.features import FEATURE_NAMES, posture_features
from classifier.plausibility import PlausibilityGuard, PlausibilityParams, implausible
from tests.classifier import skeletons as sk

IDX = {n: i for i, n in enumerate(FEATURE_NAMES)}


def _f(thigh, shank, trunk=3.0):
    return posture_features(sk.pose(thigh, shank, trunk), "+z")


def test_real_postures_and_steady_movement_are_plausible():
    assert not implausible(_f(2, 1), None)
    assert not implausible(_f(88, 8), None)
    assert not implausible(_f(60, 20, 40), _f(55, 18, 36))  # 5 degrees a frame


def test_impossible_poses_and_jumps():
    leg_out = _f(95, 95)  # straight leg held out horizontally: ankle at hip height
    assert leg_out[IDX["pelvis_height"]] < 0.25 and implausible(leg_out, None)
    folded = _f(95, -55)  # knee bent 150 degrees
    assert folded[IDX["knee_flexion_deg"]] > 140 and implausible(folded, None)
    assert implausible(_f(60, 5), _f(2, 1))  # thigh 58 degrees in one frame
    assert not implausible(_f(60, 5), _f(2, 1), PlausibilityParams(max_step_deg=70.0,
                                                                    max_step_pelvis=0.5))
    missing = np.full(len(FEATURE_NAMES), np.nan)
    assert not implausible(missing, _f(2, 1))


def test_hold_ends_when_typical_again_or_after_recover_s():
    g = PlausibilityGuard(PlausibilityParams(recover_s=1.0))
    stand, glitch = _f(2, 1), _f(95, 95)
    assert not g.update(stand, 0.0, True)
    assert g.update(glitch, 0.1, False)
    assert g.update(glitch, 0.2, False)
    assert g.update(stand, 0.3, True)  # the jump back is a jump too
    assert not g.update(stand, 0.4, True)  # typical of the held posture: glitch over
    # a jump into a plausible but different pose holds until it has lasted recover_s
    seated = _f(88, 8)
    assert g.update(seated, 0.5, False)
    assert g.update(seated, 0.6, False)  # plausible from here
    assert g.update(seated, 1.5, False)
    assert not g.update(seated, 1.6, False)
    assert not g.update(np.full(len(FEATURE_NAMES), np.nan), 1.7, False)
