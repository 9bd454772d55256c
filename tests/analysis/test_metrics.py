"""TUG metrics on synthetic gaits with known steps, speeds, turns and trunk lean."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.features import compute_signals
from analysis.metrics import step_frames, trial_metrics
from analysis.tug import analyse
from tests.analysis import synthetic as syn

FPS = 30.0
Z = np.array([0.0, 0.0, 1.0])


@pytest.fixture(scope="module")
def analysed(model):
    """The synthetic recording (left and right turns) analysed, with its track."""
    out = {}
    for side in (1, -1):
        pts, track = syn.recording((side,))
        out[side] = (analyse(pts, None, "+z", model, "synthetic", rate=FPS), track)
    return out


def _metrics(analysed, side: int = 1, posture: list[str] | None = None):
    res, track = analysed[side]
    return trial_metrics(res.signals, res.segmentation.trials[0], posture), track, \
        res.signals


def test_step_count_on_a_gait_with_known_steps():
    # 8 steps of 0.5 m at 1.2 m/s: one ankle-separation extreme per step
    track = syn.Track()
    syn.sit(track, 0.5)
    track.h[-1] = syn.STAND_H
    syn.walk(track, 4.0, 1.2, "walk_out", step_m=0.5)
    sig = compute_signals(syn.render(track), Z, FPS)
    frames = step_frames(sig)
    assert len(frames) == 8
    # steps every 0.5 m / 1.2 m/s
    assert np.diff(frames / FPS) == pytest.approx(np.full(7, 0.5 / 1.2), abs=0.05)


def test_walk_metrics(analysed):
    m, _track, _ = _metrics(analysed)
    assert m.steps == {"walk_out": 4, "walk_back": 3}  # 2.4 m and 1.8 m at 0.6 m per step
    walk_s = m.phase_durations_s["walk_out"] + m.phase_durations_s["walk_back"]
    assert m.cadence_steps_per_min == pytest.approx(60 * 7 / walk_s, abs=0.1)
    assert m.cadence_steps_per_min == pytest.approx(100.0, abs=10.0)  # 1 m/s, 0.6 m steps
    assert m.gait_speed_m_s["walk_out"] == pytest.approx(1.0, abs=0.05)
    assert m.gait_speed_m_s["walk_back"] == pytest.approx(1.0, abs=0.07)
    assert m.walk_distance_m == pytest.approx(2.8 + 0.2, abs=0.05)  # to the far side of the arc


def test_total_time_and_phase_durations(analysed):
    m, track, _ = _metrics(analysed)
    b = track.boundaries[0]
    assert m.total_time_s == pytest.approx(b["seated"] - b["start"], abs=0.5)
    assert not m.total_time_at_least
    # each duration is rounded to the millisecond
    assert sum(m.phase_durations_s.values()) == pytest.approx(
        m.total_time_s, abs=0.0005 * len(m.phase_durations_s) + 1e-9)
    assert m.phase_durations_s["turn"] == pytest.approx(1.6, abs=0.25)


@pytest.mark.parametrize(("side", "name"), [(1, "left"), (-1, "right")])
def test_turn_side_angle_and_peak_velocity(analysed, side, name):
    m, _, _ = _metrics(analysed, side)
    assert m.turn_side == name
    assert m.turn_angle_source == "body heading"
    assert m.turn_angle_deg == pytest.approx(180.0, abs=10.0)
    # heading = 180 deg * (1 - cos(pi t / T)) / 2 over T = 1.6 s: peak 180 * pi / (2 T)
    assert m.turn_peak_velocity_deg_s == pytest.approx(180 * np.pi / (2 * 1.6), rel=0.08)
    assert m.turn_duration_s == pytest.approx(1.6, abs=0.25)


def test_no_peak_turn_velocity_from_the_walking_direction(model):
    """A sensor that takes the back for a front (the Kinect: left and right exchanged while
    the person walks away): the body heading does not face the travel, so the turn angle
    comes from the walking direction, and its rate, the pelvis path bending at the turn
    point, is not reported as the body's peak turning velocity."""
    from iaso.skeleton import Landmark, mirror

    pts, track = syn.recording((1,))
    away = np.arange(len(pts)) < round(track.boundaries[0]["turn_start"] * FPS)
    swapped = pts.copy()
    swapped[np.ix_(away, [mirror(lm) for lm in Landmark])] = pts[np.ix_(away, list(Landmark))]
    res = analyse(swapped, None, "+z", model, "synthetic", rate=FPS)
    m = trial_metrics(res.signals, res.segmentation.trials[0])
    assert m.turn_angle_source == "walking direction"
    assert m.turn_angle_deg == pytest.approx(180.0, abs=15.0)
    assert m.turn_peak_velocity_deg_s is None


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_slow_patient_s_turn_angle_from_the_walking_direction(model, seed):
    """Four times as slow, landmarks wandering by 1 cm, the back taken for a front while
    walking away: the pelvis is under 0.25 m/s through most of the turn. The direction of
    travel taken along the path walked turns by 165-180 deg over six seeds (from the
    velocity, interpolated across the turn: 143-172 deg)."""
    from analysis.variations import Labelled, with_drift
    from iaso.skeleton import Landmark, mirror

    pts, track = syn.recording((1,), slow=4.0)
    away = np.arange(len(pts)) < round(track.boundaries[0]["turn_start"] * FPS)
    swapped = pts.copy()
    swapped[np.ix_(away, [mirror(lm) for lm in Landmark])] = pts[np.ix_(away, list(Landmark))]
    rec = with_drift(Labelled.regular(swapped, track.labels, FPS), 0.01, 0.3, seed=seed)
    res = analyse(rec.points, None, "+z", model, "synthetic", rate=FPS)
    m = trial_metrics(res.signals, res.segmentation.trials[0])
    assert m.turn_angle_source == "walking direction"
    assert m.turn_angle_deg == pytest.approx(180.0, abs=30.0)


@pytest.mark.parametrize(("turned", "angle"), [(180.0, 180.0), (540.0, None)])
def test_no_turn_angle_from_a_walking_direction_that_loops(model, monkeypatch, turned, angle):
    """A walking direction that turns by over 360 deg over the turn is a pelvis path that
    looped where the sensor lost the turning body (the dev trials three times as slow read
    up to 585 deg), which no TUG turn does: no angle and no side are read from it, while
    the turn's duration still is. (The direction of travel here turns by ``turned`` over
    the trial's turn phase.)"""
    import analysis.metrics as metrics
    from iaso.skeleton import Landmark, mirror

    pts, track = syn.recording((1,))
    away = np.arange(len(pts)) < round(track.boundaries[0]["turn_start"] * FPS)
    swapped = pts.copy()
    swapped[np.ix_(away, [mirror(lm) for lm in Landmark])] = pts[np.ix_(away, list(Landmark))]
    res = analyse(swapped, None, "+z", model, "synthetic", rate=FPS)
    trial = res.segmentation.trials[0]
    (a, z), = [(p[1], p[2]) for p in trial.phases if p[0] == "turn"]
    ramp = turned * np.clip((np.arange(len(res.signals)) - a) / (z - 1 - a), 0.0, 1.0)
    monkeypatch.setattr(metrics, "path_heading_deg", lambda sig: ramp)
    m = trial_metrics(res.signals, trial)
    assert m.turn_angle_source == "walking direction"
    assert m.turn_angle_deg == (pytest.approx(angle) if angle else None)
    assert m.turn_side == ("left" if angle else None)
    assert m.turn_duration_s == pytest.approx((z - a) / FPS, abs=0.001)


def test_trunk_flexion_peak_in_the_transitions(analysed):
    m, _, _ = _metrics(analysed)
    # the synthetic trunk goes from -5 to +35 degrees in both transitions
    assert m.trunk_flexion_peak_deg["sit_to_stand"] == pytest.approx(35.0, abs=2.0)
    assert m.trunk_flexion_peak_deg["turn_to_sit"] == pytest.approx(35.0, abs=2.0)


def test_posture_column_summarised_per_phase(analysed):
    res, track = analysed[1]
    labels = np.asarray(track.labels)
    posture = ["sit" if c in (0, 1) and i < 100 else "stand" for i, c in enumerate(labels)]
    sig, seg = res.signals, res.segmentation
    m = trial_metrics(sig, seg.trials[0], posture)
    assert m.posture is not None
    assert m.posture["walk_out"] == {"stand": 1.0}
    assert set(m.posture["sit_to_stand"]) == {"sit", "stand"}
    assert trial_metrics(sig, seg.trials[0]).posture is None
