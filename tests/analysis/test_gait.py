"""Gait parameters on a synthetic walk whose steps are known exactly."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.gait import gait_parameters

FPS = 60.0
STEP_M, WIDTH_M, STRIDE_F, STANCE_F = 0.6, 0.2, 60, 36  # stance 60 %, swing 24 frames


def _min_jerk(t: np.ndarray) -> np.ndarray:
    return 10 * t**3 - 15 * t**4 + 6 * t**5


def synthetic_walk(heading_deg: float = 30.0, n: int = 290, origin=(1.0, -2.0)):
    """Heels and toes (n, 2, 3) of a straight walk, and the true events per side.

    Left heel strikes at frames 10 + 60 k (k = 0..4) at 1.2 k m along the walk, right at
    40 + 60 k (k = 0..3) at 0.6 + 1.2 k m; each toe-off 36 frames after its heel strike;
    swings follow a minimum-jerk path with a 5 cm lift. The left foot stands at the start,
    the right foot 0.6 m behind it.
    """
    a = np.radians(heading_deg)
    u = np.array([np.cos(a), np.sin(a)])
    left_dir = np.array([-u[1], u[0]])  # z up: the walker's left
    heel = np.zeros((n, 2, 3))
    truth = {}
    for s, (first, start_m, count, lateral) in enumerate(
            [(10, 0.0, 5, WIDTH_M / 2), (40, STEP_M, 4, -WIDTH_M / 2)]):
        strikes = [first + STRIDE_F * k for k in range(count)]
        rests = [start_m + 2 * STEP_M * k for k in range(count)]
        x = np.full(n, rests[0] if s == 0 else rests[0] - 2 * STEP_M)
        z = np.zeros(n)
        offs = []
        prev_rest = x[0]
        for k, (h, r) in enumerate(zip(strikes, rests, strict=True)):
            off = h - (STRIDE_F - STANCE_F)  # the toe-off before this heel strike
            if k == 0 and s == 0:
                x[:] = r  # already standing there
                continue
            tau = (np.arange(off, h + 1) - off) / (h - off)
            x[off:h + 1] = prev_rest + (r - prev_rest) * _min_jerk(tau)
            z[off:h + 1] = 0.05 * np.sin(np.pi * tau)
            x[h + 1:] = r
            offs.append(off)
            prev_rest = r
        truth[("left", "right")[s]] = (strikes[1:] if s == 0 else strikes, offs)
        xy = np.asarray(origin) + x[:, None] * u + lateral * left_dir
        heel[:, s, :2], heel[:, s, 2] = xy, 0.05 + z
    toe = heel.copy()
    toe[:, :, :2] += 0.2 * u
    toe[:, :, 2] -= 0.04
    return heel, toe, truth


@pytest.mark.parametrize("heading_deg", [0.0, 30.0, 200.0])
def test_a_synthetic_walk_gives_its_known_steps(heading_deg):
    heel, toe, truth = synthetic_walk(heading_deg)
    out = gait_parameters(heel, toe, FPS, {"walk_out": (0, len(heel))})["walk_out"]
    for side in ("left", "right"):
        strikes, offs = truth[side]
        assert out[side]["heel_strike_frames"] == strikes, side
        assert out[side]["toe_off_frames"] == offs, side
        assert out[side]["step_length_m"] == pytest.approx(STEP_M, abs=1e-3)
        assert out[side]["stride_length_m"] == pytest.approx(2 * STEP_M, abs=1e-3)
        assert out[side]["stride_time_s"] == pytest.approx(STRIDE_F / FPS)
        assert out[side]["stance_s"] == pytest.approx(STANCE_F / FPS)
        assert out[side]["swing_s"] == pytest.approx((STRIDE_F - STANCE_F) / FPS)
        assert out[side]["stance_percent"] == pytest.approx(60.0)
    assert out["steps"] == 9 - 1  # the left foot's first "strike" is standing there
    assert out["cadence_steps_per_min"] == pytest.approx(120.0)
    assert out["gait_speed_m_s"] == pytest.approx(STEP_M / 0.5, abs=1e-3)
    assert out["step_width_m"] == pytest.approx(WIDTH_M, abs=1e-3)
    # each foot's stance (36) overlaps the other's twice per stride by 36 - 30 frames
    assert out["double_support_percent"] == pytest.approx(100 * 2 * 6 / STRIDE_F)


def test_measurement_noise_moves_heel_strikes_by_at_most_two_frames():
    heel, toe, truth = synthetic_walk()
    rng = np.random.default_rng(3)
    heel = heel + rng.normal(0, 0.002, heel.shape)  # 2 mm, as after the offline filter
    toe = toe + rng.normal(0, 0.002, toe.shape)
    out = gait_parameters(heel, toe, FPS, {"walk": (0, len(heel))})["walk"]
    for side in ("left", "right"):
        got = np.array(out[side]["heel_strike_frames"])
        assert len(got) == len(truth[side][0])
        assert np.abs(got - truth[side][0]).max() <= 2  # 33 ms
    assert out["cadence_steps_per_min"] == pytest.approx(120.0, abs=2.0)
    assert out["step_width_m"] == pytest.approx(WIDTH_M, abs=0.01)


def test_two_walks_are_measured_apart_and_standing_still_has_no_steps():
    heel, toe, _ = synthetic_walk()
    still = np.repeat(heel[:1], 60, axis=0), np.repeat(toe[:1], 60, axis=0)
    out = gait_parameters(*still, FPS, {"walk_out": (0, 60)})["walk_out"]
    assert out == {"steps": 0, "implausible": []}
    # the same walk twice, the second going on from where the first ended (4.8 m on)
    heel2, toe2, _ = synthetic_walk(origin=(1.0 + 4.8 * np.cos(np.radians(30)),
                                            -2.0 + 4.8 * np.sin(np.radians(30))))
    both = gait_parameters(np.concatenate([heel, heel2]), np.concatenate([toe, toe2]), FPS,
                           {"walk_out": (0, 290), "walk_back": (290, 580)})
    assert both["walk_out"]["steps"] == both["walk_back"]["steps"] == 8


def test_bad_shapes_are_refused():
    with pytest.raises(ValueError, match=r"shape \(N, 2, 3\)"):
        gait_parameters(np.zeros((5, 3)), np.zeros((5, 3)), FPS, {})


def test_figures_outside_human_gait_are_named():
    """A sensor that loses the feet (a Kinect seeing a back) gives cadences no one walks at:
    they are listed, so the report can say the figure is the sensor's, not the gait's."""
    from analysis.gait import implausible

    walk = {"steps": 9, "cadence_steps_per_min": 415.4, "step_width_m": 0.2,
            "double_support_percent": 20.0,
            "left": {"step_length_m": 0.003, "stance_percent": 60.0},
            "right": {"step_length_m": 0.5, "stance_percent": 95.0}}
    assert implausible(walk) == ["cadence_steps_per_min 415.4", "left.step_length_m 0.003",
                                 "right.stance_percent 95"]
    assert implausible({"steps": 0}) == []


def _filled_across(x: np.ndarray, lo: int, hi: int) -> np.ndarray:
    """``x`` (N, 2, 3) with frames [lo, hi) replaced by the straight line between the
    frames around them, as the analysis fills a gap in tracking."""
    out = x.copy()
    w = (np.arange(lo, hi) - (lo - 1)) / (hi - (lo - 1))
    out[lo:hi] = (1 - w)[:, None, None] * x[lo - 1] + w[:, None, None] * x[hi]
    return out


def test_no_event_or_step_is_counted_across_a_gap_in_tracking():
    """Feet unseen over frames 95-134 (filled by straight lines, as the analysis fills
    them): the right strike at 100 and the left one at 130 fall in the gap. Every step and
    stride that does not span it keeps its exact figures."""
    heel, toe, truth = synthetic_walk()
    lo, hi = 95, 135
    heel, toe = _filled_across(heel, lo, hi), _filled_across(toe, lo, hi)
    seen = np.ones(len(heel), dtype=bool)
    seen[lo:hi] = False
    out = gait_parameters(heel, toe, FPS, {"walk": (0, len(heel))}, seen)["walk"]
    for side in ("left", "right"):
        kept = [f for f in truth[side][0] if not lo <= f < hi]
        assert out[side]["heel_strike_frames"] == kept, side
        assert not any(lo <= f < hi for f in out[side]["toe_off_frames"]), side
        assert out[side]["stride_time_s"] == pytest.approx(STRIDE_F / FPS)
        assert out[side]["stride_length_m"] == pytest.approx(2 * STEP_M, abs=1e-3)
    assert out["steps"] == 6  # right 40, 160, 220; left 70, 190, 250
    assert out["cadence_steps_per_min"] == pytest.approx(120.0)
    assert out["gait_speed_m_s"] == pytest.approx(STEP_M / 0.5, abs=1e-3)



def test_both_feet_striking_in_one_frame_is_no_step():
    """The left foot strikes at 70 and 130, the right foot, standing until frame 100 and
    then moved along with the left one (feet filled alike across a gap), only at 130: two
    strikes in one frame are no step, and no cadence comes of a zero step time (it was a
    ZeroDivisionError on a dev trial with a gap in tracking)."""
    heel, toe, _ = synthetic_walk()
    heel[:, 1], toe[:, 1] = heel[:, 0], toe[:, 0]
    heel[:100, 1], toe[:100, 1] = heel[100, 0], toe[100, 0]
    out = gait_parameters(heel, toe, FPS, {"walk": (0, 150)})["walk"]
    assert out["left"]["heel_strike_frames"] == [70, 130]
    assert out["right"]["heel_strike_frames"] == [130]
    assert out["cadence_steps_per_min"] is None
    assert out["gait_speed_m_s"] is None
