"""Standing stops found, slow movements not taken for them; the tempo of a slowed trial."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from analysis.canonical import (
    OWN_TEMPO_RATIO,
    RAMP_S,
    canonicalize,
    compressed_spans,
    local_rate,
    uninterrupted,
    upright_at_tempo,
    with_tempo,
)
from analysis.features import compute_signals
from analysis.model import SHIPPED_MODEL, TugModel
from analysis.pauses import SLOW_TEMPO, PauseRule, find_pauses
from analysis.segmentation import Params, find_bouts
from analysis.signals import runs
from analysis.tempo import (
    TEMPO_RANGE,
    durations_of,
    movement_durations,
    movement_spans,
    tempo_factor,
)
from analysis.tug import analyse
from analysis.variations import FAMILIES, Labelled, phases_retimed, retimed, with_drift
from tests.analysis import synthetic as syn

FPS = 30.0
Z = np.array([0.0, 0.0, 1.0])
MODEL = TugModel.load(SHIPPED_MODEL)


def _pauses(pts: np.ndarray) -> list[tuple[float, float]]:
    return [(a / FPS, b / FPS) for a, b in runs(find_pauses(compute_signals(pts, Z, FPS)))]


@pytest.mark.parametrize("stop_s", [1.5, 10.0])
def test_a_stop_before_the_turn_is_one_pause_of_its_length(stop_s):
    pts, track = syn.recording(stop_before_turn_s=stop_s)
    (a, b), = _pauses(pts)
    turn = track.boundaries[0]["turn_start"]
    assert a == pytest.approx(turn - stop_s, abs=0.15)
    assert b == pytest.approx(turn, abs=0.15)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_slow_patient_s_stop_in_noisy_landmarks_stays_one_pause(seed):
    """A patient twice as slow stops for 6 s before the turn, seen with 1.5 cm of noise on
    every joint: the noise lifts the body's turning rate above 15 deg/s for a frame or a
    few, which split the stop into pieces without the 0.3 s break rule and the sway rule;
    with them, the stop is one pause of its length."""
    _, track = syn.recording(stop_before_turn_s=6.0, slow=2.0)
    sig = compute_signals(syn.render(track, 0.015, seed=seed), Z, FPS)
    (a, b), = runs(find_pauses(sig))
    turn = track.boundaries[0]["turn_start"]
    assert a / FPS == pytest.approx(turn - 6.0, abs=0.2)
    assert b / FPS == pytest.approx(turn, abs=0.25)
    assert len(runs(find_pauses(sig, PauseRule(max_break_s=0.0, max_sway_s=0.0)))) >= 2


def test_walking_turning_rising_and_sitting_hold_no_pause():
    pts, _ = syn.recording((1, -1))
    assert _pauses(pts) == []
    # twice as slow: still moving (0.5 m/s walks, 90 deg/s turns)
    slow, _ = syn.recording(slow=2.0)
    assert _pauses(slow) == []


def test_a_short_stand_is_no_pause_and_the_rule_is_in_physical_units():
    pts, _ = syn.recording(pause_s=0.8)
    assert _pauses(pts) == []
    assert len(_pauses(syn.recording(pause_s=1.5)[0])) == 1
    sig = compute_signals(syn.recording(pause_s=1.5)[0], Z, FPS)
    assert not find_pauses(sig, PauseRule(min_s=2.0)).any()


@pytest.mark.parametrize("speed", [0.5, 2.0])
def test_the_tempo_of_a_trial_played_slower_or_faster(speed):
    pts, track = syn.recording()
    rec = Labelled.regular(pts, track.labels, FPS)

    def durations(r: Labelled) -> dict[str, float]:
        sig = compute_signals(r.points, Z, FPS)
        return movement_durations(sig, find_bouts(sig, Params()))

    ref = durations(rec)
    assert set(ref) == {"rise", "sit", "bout", "turn"}
    assert tempo_factor(ref, ref) == 1.0
    got = durations(retimed(rec, speed))
    assert tempo_factor(got, ref) == pytest.approx(1 / speed, rel=0.05)
    # the turn is timed to the walk back reaching 0.3 m/s, which a slower walker reaches
    # later still: half as fast, the turn reads 2.7x as long (not 2x)
    assert 0.9 / speed < got["turn"] / ref["turn"] < 1.4 / speed


def test_tempo_factor_bounds_and_nothing_to_compare():
    assert tempo_factor({}, {"rise": 1.0}) == 1.0
    assert tempo_factor({"rise": 100.0}, {"rise": 1.0}) == TEMPO_RANGE[1]
    # the median of the log ratios: one odd movement does not move it
    assert tempo_factor({"rise": 2.0, "sit": 2.2, "bout": 9.0},
                        {"rise": 1.0, "sit": 1.0, "bout": 1.0}) == pytest.approx(2.2)


#: A rise from frame 100 to 124 (0.8 s at 30 frames/s) against a reference of 0.32 s: its own
#: tempo is 2.5; windows of 2 durations before it and 0.5 after.
RISE = [("rise", 100.0, 124.0, 24.0)]
REF, WINDOWS = {"rise": 0.32}, {"rise": (2.0, 0.5)}


def test_a_movement_slower_than_the_rest_is_played_at_its_own_tempo_over_its_window():
    rate, own = local_rate(200, FPS, RISE, REF, 1.0, WINDOWS)
    assert own == {"rise": pytest.approx(2.5)}
    # the window is frames 52-136; the tempo ramps over 0.3 s (9 frames) at its edges
    np.testing.assert_allclose(rate[57:132], 2.5)
    np.testing.assert_allclose(rate[:48], 1.0)
    np.testing.assert_allclose(rate[141:], 1.0)
    assert np.all(np.diff(rate[45:60]) >= 0) and np.all(np.diff(rate[128:145]) <= 0)
    # within the ratio of the rest of the trial: one tempo throughout
    assert local_rate(200, FPS, RISE, REF, 2.5 / OWN_TEMPO_RATIO * 1.01, WINDOWS) == (None, {})
    assert local_rate(200, FPS, RISE, REF, 1.0, {}) == (None, {})
    # a rise with a frame filled across a gap in tracking keeps the recording's tempo
    seen = np.ones(200, dtype=bool)
    seen[110] = False
    assert local_rate(200, FPS, RISE, REF, 1.0, WINDOWS, seen) == (None, {})
    seen[110], seen[60] = True, False  # outside the rise itself: no matter
    assert local_rate(200, FPS, RISE, REF, 1.0, WINDOWS, seen)[1] == {"rise": pytest.approx(2.5)}


def test_a_movement_inside_its_phase_found_is_played_at_its_own_tempo_where_it_overlaps():
    # the window learnt is frames 52-136, the phase found 70-160: its own tempo over 70-136
    rate, own = local_rate(200, FPS, RISE, REF, 1.0, WINDOWS, None, [("rise", 70, 160)])
    assert own == {"rise": pytest.approx(2.5)}
    np.testing.assert_allclose(rate[75:132], 2.5)  # but for the 9-frame ramps
    np.testing.assert_allclose(rate[:66], 1.0)
    np.testing.assert_allclose(rate[141:], 1.0)
    # a phase of another movement, or one not holding the rise: the window learnt
    learnt, _ = local_rate(200, FPS, RISE, REF, 1.0, WINDOWS)
    for other in [("turn", 70, 160)], [("rise", 130, 160)], [("rise", 40, 90)]:
        np.testing.assert_array_equal(
            local_rate(200, FPS, RISE, REF, 1.0, WINDOWS, None, other)[0], learnt)


def test_a_slow_rise_is_played_at_its_own_tempo_within_the_phase_found():
    """Found again over its phase (`phase_windows`): the rise's own tempo holds where the
    window learnt and the phase found (start to standing) overlap. Here the window learnt
    begins 0.53 s before the start found, and there the trial's tempo holds now."""
    pts, track = syn.recording((1,))
    slow = phases_retimed(Labelled.regular(pts, np.asarray(track.labels) % 6, FPS),
                          {"sit_to_stand": 0.4})
    res = analyse(slow.points, None, "+z", MODEL, "synthetic", rate=FPS)
    canon = res.canonical
    (trial,) = res.segmentation.trials
    a, b = (int(np.searchsorted(canon.kept, trial.boundaries[n])) for n in ("start", "standing"))
    ((_, ra, rb, _),) = [s for s in canon.spans if s[0] == "rise"]
    before, after = MODEL.tempo_windows["rise"]
    lo, hi = int(np.floor(ra - before * (rb - ra))), int(np.ceil(rb + after * (rb - ra)))
    assert lo < a < hi < b
    ramp = round(RAMP_S * FPS) // 2 + 1
    np.testing.assert_allclose(canon.rate[a + ramp:hi - ramp], canon.own_tempo["rise"])
    np.testing.assert_allclose(canon.rate[:a - ramp], canon.tempo)
    walk = int(np.searchsorted(canon.kept, trial.boundaries["turn_start"]))
    np.testing.assert_allclose(canon.rate[hi + ramp:walk - 3 * ramp], canon.tempo)
    assert (a - lo) / FPS == pytest.approx(0.53, abs=0.02)


def test_a_recording_runs_on_except_across_a_gap_in_tracking_or_a_stop():
    pts = np.zeros((12, 33, 3))
    pts[3, 23] = np.nan  # a hip unseen
    kept = np.array([0, 1, 2, 3, 4, 5, 9, 10, 11])  # frames 6-8 a stop set aside
    expected = np.ones(9, dtype=bool)
    expected[[3, 6]] = False  # the unseen frame; the first frame after the stop
    np.testing.assert_array_equal(uninterrupted(pts, kept), expected)


def test_a_sitting_down_held_half_way_is_interrupted_by_a_stop():
    """A 3 s hold half way down is a stop set aside (`analysis.pauses`). The slowing into
    and out of it is left and would read as a slow sitting down (on the Kinect trials some
    twice as slow as it is), so the movement is not `uninterrupted`: it keeps the recording's
    tempo (`local_rate`) and is left out of that tempo, which comes from the rise and the
    time upright alone."""
    pts, track = syn.recording()
    held = FAMILIES["3 s hold half way down"](Labelled.regular(pts, track.labels, FPS), 0)
    canon, _ = canonicalize(held.points, Z, MODEL)
    assert 3.0 <= np.count_nonzero(canon.pauses) / FPS <= 4.0  # the hold and its 0.5 s ramps
    (sit,) = [s for s in compressed_spans(held.points[canon.kept], Z, FPS) if s[0] == "sit"]
    whole = uninterrupted(held.points, canon.kept)
    assert not whole[int(sit[1]):int(sit[2]) + 1].all()
    assert "sit" not in canon.own_tempo
    others = [s for s in compressed_spans(held.points[canon.kept], Z, FPS) if s[0] != "sit"]
    assert canon.tempo == tempo_factor(durations_of(others, FPS), MODEL.tempo_reference_s)
    assert canon.tempo != tempo_factor(durations_of([*others, sit], FPS),
                                       MODEL.tempo_reference_s)


def test_a_recording_played_at_a_local_tempo_maps_back_to_its_frames():
    pts = np.cumsum(np.ones((200, 33, 3)), axis=0) / 200
    kept = np.arange(200)
    rate, _ = local_rate(200, FPS, RISE, REF, 1.0, WINDOWS)
    canon = with_tempo(pts, kept, np.zeros(200, bool), 1.0, FPS, rate)
    # the 84-frame window takes 84 / 2.5 frames: 50 fewer in all (the ramps round it)
    assert len(canon.points) == pytest.approx(200 - 84 * (1 - 1 / 2.5), abs=2)
    # every kept frame's canonical frame maps back at or before it, to within the compression
    c = canon._kept_canonical()
    back = np.array([canon.grid_of(int(f)) for f in c])
    assert np.all(back <= kept) and np.all(kept - back <= 3)
    labels = (np.arange(200) >= 110).astype(np.int64)
    first = int(np.flatnonzero(canon.labels(labels))[0])
    assert canon.grid_of(first) == pytest.approx(110, abs=3)


def test_a_rise_slower_than_the_walk_has_its_own_tempo():
    pts, track = syn.recording()
    rec = Labelled.regular(pts, track.labels, FPS)
    slow = phases_retimed(rec, {"sit_to_stand": 0.4})
    assert slow.boundary_s("standing") - slow.boundary_s("start") == pytest.approx(
        (rec.boundary_s("standing") - rec.boundary_s("start")) / 0.4, abs=1 / FPS)

    def spans(r: Labelled) -> dict[str, float]:
        sig = compute_signals(r.points, Z, FPS)
        return {n: (b - a) / FPS for n, a, b, _ in movement_spans(sig, find_bouts(sig, Params()))}

    ref, got = spans(rec), spans(slow)
    assert got["rise"] == pytest.approx(ref["rise"] / 0.4, rel=0.05)
    assert got["sit"] == pytest.approx(ref["sit"], rel=0.05)


def test_a_slow_turn_s_seconds_count_in_the_time_upright_at_the_trial_s_tempo():
    bout, turn = ("bout", 0.0, 240.0, 240.0), ("turn", 100.0, 160.0, 60.0)
    # 60 frames of turn three times as slow as the trial: they count as 20
    assert upright_at_tempo([bout], [bout, turn], "turn", 3.0, 1.0) == [
        ("bout", 0.0, 200.0, 200.0)]
    # only the part inside the bout; other movements as they are
    late = ("turn", 220.0, 280.0, 60.0)
    rise = ("rise", -10.0, 5.0, 15.0)
    assert upright_at_tempo([rise, bout], [bout, late], "turn", 2.0, 1.0) == [
        rise, ("bout", 0.0, 230.0, 230.0)]


def test_a_turn_slower_than_the_rest_leaves_the_trial_s_tempo_nearly_as_it_was():
    """Only the turn 2.5 times as slow: it is played at its own tempo, and the seconds it
    adds to the time upright no longer read the whole trial as slower (1.39 times slower
    than the reference against 1.11 unchanged before `upright_at_tempo`, and the sitting
    down then played at its own tempo too)."""
    pts, track = syn.recording()
    rec = Labelled.regular(pts, track.labels, FPS)
    base, _ = canonicalize(rec.points, Z, MODEL)
    canon, _ = canonicalize(phases_retimed(rec, {"turn": 0.4}).points, Z, MODEL)
    assert canon.own_tempo["turn"] > OWN_TEMPO_RATIO * canon.tempo
    assert canon.tempo == pytest.approx(base.tempo, rel=0.12)
    assert "sit" not in canon.own_tempo and "rise" not in canon.own_tempo


def test_a_slow_patient_s_stops_are_judged_on_their_scale():
    """Above 1.5 times the trials' tempo the speed limit shrinks with it, never under twice
    the rates' noise; the rest of the rule stays."""
    rule = PauseRule()
    assert rule.at_tempo(1.2, 0.01) == rule
    slow = rule.at_tempo(4.5, 0.01)
    assert slow.speed_m_s == pytest.approx(0.1 * 1.5 / 4.5)
    assert (slow.rotation_deg_s, slow.min_s, slow.max_break_s) == (15.0, 1.0, 0.3)
    assert rule.at_tempo(4.5, 0.03).speed_m_s == pytest.approx(0.06)


@pytest.mark.parametrize("seed", [2, 3])
def test_a_slow_patient_s_stop_stays_one_pause_in_wandering_noise(seed):
    """Four times as slow, a 6 s stop before the turn, landmarks wandering by 1 cm over
    0.3 s: the speed limit at the patient's tempo (0.034 m/s) is one the noise crosses every
    second or so. Read over the windows of that tempo, with the sways that go nowhere kept
    in it, the stop is one pause of its length (its ends within 0.15 s in the patient's own
    time); the rule with neither splits it in three."""
    pts, track = syn.recording(stop_before_turn_s=6.0, slow=4.0)
    rec = with_drift(Labelled.regular(pts, track.labels, FPS), 0.01, 0.3, seed=seed)
    canon, sig = canonicalize(rec.points, Z, MODEL)
    turn = track.boundaries[0]["turn_start"]
    (a, b), = [r for r in runs(canon.pauses) if r[1] - r[0] > 2 * FPS]
    assert a / FPS == pytest.approx(turn - 6.0, abs=0.6)
    assert b / FPS == pytest.approx(turn, abs=0.6)
    rule = PauseRule().at_tempo(canon.tempo, 0.0)
    assert rule.window_scale == pytest.approx(canon.tempo / SLOW_TEMPO)
    plain = replace(rule, max_sway_s=0.0, window_scale=1.0)
    inside = [r for r in runs(find_pauses(sig, plain)) if turn - 7.0 < r[0] / FPS < turn]
    assert len(inside) == 3


def test_a_stop_of_a_slow_patient_is_still_a_pause():
    """Twice as slow and four times as slow, with a 6 s stop before the turn: the stop is
    still a pause of its length, judged at the patient's tempo (its ends within 0.15 s in
    the patient's own time). The figure four times as slow also eases into its sitting down
    for about a second below even its own speed limit: a second pause, short."""
    for slow in (2.0, 4.0):
        pts, track = syn.recording(stop_before_turn_s=6.0, slow=slow)
        canon, _ = canonicalize(pts, Z, MODEL)
        assert canon.tempo > SLOW_TEMPO  # so the rule at its tempo applies
        (a, b), *others = sorted(runs(canon.pauses), key=lambda r: r[0] - r[1])
        turn = track.boundaries[0]["turn_start"]
        assert a / FPS == pytest.approx(turn - 6.0, abs=0.15 * slow), slow
        assert b / FPS == pytest.approx(turn, abs=0.15 * slow), slow
        assert all(z - y < 1.5 * FPS for y, z in others), slow
