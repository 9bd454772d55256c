"""The temporal state machine: hysteresis, dwell, unknown, offline centring."""

from __future__ import annotations

import numpy as np

from classifier.temporal import (
    CausalStabilizer,
    StabilityParams,
    centred_mean,
    runs,
    stabilize_offline,
)

FPS = 30.0


def _live(p, dist=None, params=None):
    m = CausalStabilizer(params)
    d = np.zeros((len(p), 2)) if dist is None else dist
    return [m.update(p[i], i / FPS, tuple(d[i]))[0] for i in range(len(p))]


def test_step_switches_after_the_causal_window():
    p = np.r_[np.zeros(30), np.ones(30)]
    labels = _live(p, params=StabilityParams(window_s=0.1))
    assert labels[:30] == ["sitting"] * 30
    first = labels.index("standing")
    # mean of the last 3 frames reaches 0.7 at the third standing frame
    assert first == 32


def test_no_change_inside_the_hysteresis_band():
    rng = np.random.default_rng(1)
    p = np.r_[np.zeros(15), 0.5 + 0.15 * rng.uniform(-1, 1, 200)]
    assert set(_live(p)) == {"sitting"}


def test_minimum_dwell():
    p = np.r_[np.zeros(30), np.ones(3), np.zeros(3), np.ones(30)]
    labels = _live(p, params=StabilityParams(window_s=1e-9, min_dwell_s=0.5))
    changes = [i for i in range(1, len(labels)) if labels[i] != labels[i - 1]]
    assert len(changes) == 1 and changes[0] == 30  # the blip back is ignored


def test_atypical_pose_never_flips_the_label():
    p = np.r_[np.ones(30), np.zeros(30)]
    dist = np.zeros((60, 2))
    dist[30:, 0] = 5.0  # "sitting" by vote, but nothing like any sitting sample
    assert set(_live(p, dist)) == {"standing"}


def test_lost_person_becomes_unknown_then_recovers():
    p = np.r_[np.ones(30), np.full(30, np.nan), np.zeros(30)]
    labels = _live(p, params=StabilityParams(lost_after_s=0.5))
    assert labels[29] == "standing"
    assert labels[30 + 10] == "standing"  # short gap holds the label
    assert labels[30 + 16] == "unknown"
    assert labels[-1] == "sitting"
    assert _live(np.full(5, np.nan)) == ["unknown"] * 5


def test_offline_switch_centred_between_typical_frames():
    n = 90
    t = np.arange(n) / FPS
    p = np.r_[np.zeros(40), np.ones(50)]
    dist = np.zeros((n, 2))
    dist[30:60] = 3.0  # frames 30..59: moving, typical of neither posture
    labels, conf = stabilize_offline(p, t, dist)
    assert list(labels).index("standing") == 45  # ceil((29 + 60) / 2)
    assert set(labels[:45]) == {"sitting"} and set(labels[45:]) == {"standing"}
    assert conf.min() >= 0.0 and conf.max() <= 1.0


def test_offline_removes_short_excursions():
    t = np.arange(120) / FPS
    p = np.r_[np.ones(50), np.zeros(12), np.ones(58)]  # 0.4 s of "sitting" while walking
    labels, _ = stabilize_offline(p, t, params=StabilityParams(min_run_s=0.6))
    assert set(labels) == {"standing"}
    long_p = np.r_[np.ones(50), np.zeros(30), np.ones(40)]
    labels, _ = stabilize_offline(long_p, t)
    assert [r[2] for r in runs(labels)] == ["standing", "sitting", "standing"]


def test_offline_unknown_when_lost():
    t = np.arange(100) / FPS
    p = np.r_[np.zeros(30), np.full(40, np.nan), np.zeros(30)]
    labels, conf = stabilize_offline(p, t)
    assert labels[50] == "unknown" and conf[50] == 0.0
    assert labels[0] == labels[-1] == "sitting"


def test_centred_mean_and_runs():
    t = np.arange(5.0)
    np.testing.assert_allclose(centred_mean(np.array([0, 1, np.nan, 3, 4.0]), t, 2.0),
                               [0.5, 0.5, 2.0, 3.5, 3.5])
    assert runs(np.array(["a", "a", "b", "a"])) == [(0, 1, "a"), (2, 2, "b"), (3, 3, "a")]
    assert runs(np.array([])) == []
