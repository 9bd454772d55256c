"""Boundary voters: a known event recovered from votes at any frame rate, the bounded
correction, order and missing boundaries."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.channels import CHANNELS
from analysis.voting import LAGS_S, fit_voter, lagged, vote, vote_all

C = len(CHANNELS)


def _ramp_recording(event_s: float, fps: float, n_s: float = 8.0) -> np.ndarray:
    """(N, C) signals: channel 0 is a ramp (seconds to the event, clipped at +-2 s), the
    others a smooth step at the event, so the distance to the event is readable."""
    t = np.arange(int(n_s * fps)) / fps - event_s
    x = np.zeros((len(t), C))
    x[:, 0] = np.clip(t, -2, 2)
    x[:, 1:] = np.tanh(t / 0.3)[:, None]
    return x


def test_lagged_reads_each_channel_at_the_lags_in_seconds():
    x = np.arange(40, dtype=float)[:, None] * np.ones((1, C))
    f = lagged(x, np.array([20]), 30.0)
    assert f.shape == (1, C * len(LAGS_S))
    assert f.reshape(len(LAGS_S), C)[:, 0].tolist() == [20 + round(30 * lag) for lag in LAGS_S]
    f2 = lagged(x, np.array([20]), 60.0).reshape(len(LAGS_S), C)[:, 0]
    assert f2.tolist() == [min(39, max(0, 20 + round(60 * lag))) for lag in LAGS_S]


@pytest.mark.parametrize("fps", [30.0, 60.0])
def test_voter_recovers_a_known_event(fps):
    events = (3.0, 3.5, 4.0, 4.6)
    v = fit_voter([_ramp_recording(e, fps) for e in events], [round(e * fps) for e in events],
                  fps, radius_s=0.4, ridge=1.0)
    x = _ramp_recording(3.8, fps)
    true = round(3.8 * fps)
    assert vote(v, x, true - round(0.15 * fps), fps) == pytest.approx(true, abs=1)
    assert vote(v, x, true + round(0.13 * fps), fps) == pytest.approx(true, abs=1)
    # the correction is at most radius / 2 (0.2 s) from the anchor
    far = true - round(0.35 * fps)
    assert vote(v, x, far, fps) == far + round(0.2 * fps)
    assert vote(v, x[:5], 40, fps) == 40  # nothing to vote


def test_vote_all_keeps_order_and_missing_boundaries():
    events = (3.0, 3.5, 4.0)
    v = fit_voter([_ramp_recording(e, 30.0) for e in events], [round(e * 30) for e in events],
                  30.0, ridge=1.0)
    x = _ramp_recording(3.8, 30.0)
    out = vote_all({"start": 110, "standing": 112, "seated": None}, x, {"start": v}, 30.0)
    assert out == {"start": 114, "standing": 115, "seated": None}


def test_fit_voter_checks_its_input():
    with pytest.raises(ValueError, match="2 trials of signals for 3 boundary frames"):
        fit_voter([np.zeros((50, C))] * 2, [10, 20, 30], 30.0)
