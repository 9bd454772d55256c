"""Boundary voters: a known event recovered from votes, frame-rate scaling, the bounded
correction, order, JSON files and their errors."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from analysis.alignment import CHANNELS
from analysis.errors import ModelFileError
from analysis.voting import (
    LAGS,
    VOTERS_PATH,
    fit_voter,
    lagged,
    shipped_voters,
    vote,
    vote_all,
    voters_from_json,
    voters_to_json,
)

C = len(CHANNELS)


def _ramp_recording(event_s: float, fps: float, n_s: float = 8.0) -> np.ndarray:
    """(N, C) signals: channel 0 is a ramp (seconds to the event, clipped at +-2 s), the
    others a smooth step at the event, so the distance to the event is readable."""
    t = np.arange(int(n_s * fps)) / fps - event_s
    x = np.zeros((len(t), C))
    x[:, 0] = np.clip(t, -2, 2)
    x[:, 1:] = np.tanh(t / 0.3)[:, None]
    return x


def test_lagged_reads_each_channel_at_the_lags():
    x = np.arange(40, dtype=float)[:, None] * np.ones((1, C))
    f = lagged(x, np.array([20]))
    assert f.shape == (1, C * len(LAGS))
    assert f.reshape(len(LAGS), C)[:, 0].tolist() == [20 + lag for lag in LAGS]
    f2 = lagged(x, np.array([20]), rate=2.0).reshape(len(LAGS), C)[:, 0]
    assert f2.tolist() == [min(39, max(0, 20 + 2 * lag)) for lag in LAGS]


def test_voter_recovers_a_known_event_at_its_own_and_another_frame_rate():
    events = (3.0, 3.5, 4.0, 4.6)
    v = fit_voter([_ramp_recording(e, 30.0) for e in events],
                  [round(e * 30) for e in events], radius=12, ridge=1.0)
    x = _ramp_recording(3.8, 30.0)
    assert vote(v, x, anchor=round(3.8 * 30) - 5) == round(3.8 * 30)
    assert vote(v, x, anchor=round(3.8 * 30) + 4) == round(3.8 * 30)
    # the same movement recorded at 60 fps: lags, radius and votes scale with the rate
    x60 = _ramp_recording(3.8, 60.0)
    assert vote(v, x60, anchor=round(3.8 * 60) - 10, fps=60.0) == pytest.approx(3.8 * 60,
                                                                                 abs=1)
    # the correction is at most radius / 2 from the anchor
    assert vote(v, x, anchor=round(3.8 * 30) - 11) == round(3.8 * 30) - 11 + 6
    assert vote(v, x[:5], anchor=40) == 40  # nothing to vote


def test_vote_all_keeps_order_and_missing_boundaries():
    events = (3.0, 3.5, 4.0)
    v = fit_voter([_ramp_recording(e, 30.0) for e in events],
                  [round(e * 30) for e in events], ridge=1.0)
    x = _ramp_recording(3.8, 30.0)
    out = vote_all({"start": 110, "standing": 112, "seated": None}, x, {"start": v})
    assert out == {"start": 114, "standing": 115, "seated": None}


def test_json_round_trip_and_malformed_files():
    events = (3.0, 3.5, 4.0)
    v = fit_voter([_ramp_recording(e, 30.0) for e in events],
                  [round(e * 30) for e in events])
    back = voters_from_json(voters_to_json({"turn_end": replace(v, fps=25.0)}))
    assert set(back) == {"turn_end"} and back["turn_end"].fps == 25.0
    np.testing.assert_allclose(back["turn_end"].coef, v.coef, atol=1e-6)
    with pytest.raises(ModelFileError, match=r"v\.json: not a TUG voter file"):
        voters_from_json("[]", "v.json")
    bad = voters_to_json({"start": v}).replace('"coef": [', '"coef": [1.0, ', 1)
    size = C * len(LAGS)
    with pytest.raises(ModelFileError, match=rf"start\.mean/scale/coef must have {size} values"):
        voters_from_json(bad, "v.json")
    with pytest.raises(ValueError, match="2 trials of signals for 3 boundary frames"):
        fit_voter([np.zeros((50, C))] * 2, [10, 20, 30])


def test_shipped_voters_cover_every_boundary():
    voters = shipped_voters()
    assert VOTERS_PATH.exists()
    assert set(voters) <= {"start", "standing", "turn_start", "turn_end", "approach",
                           "seated"}
    assert all(v.fps == 30.0 and v.coef.shape == (C * len(LAGS),) for v in voters.values())
