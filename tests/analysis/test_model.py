"""The TUG model file: what it holds, a round trip, and every malformed field named."""

from __future__ import annotations

import json

import numpy as np
import pytest

from analysis.channels import CHANNELS, CHANNELS_WITHOUT_LINES
from analysis.errors import ModelFileError
from analysis.events import BOUNDARIES, DETECTORS
from analysis.model import FORMAT, SHIPPED_MODEL, VERSION, TugModel
from analysis.voting import LAGS_S, VOTED_BOUNDARIES


def test_the_shipped_model_says_what_it_was_fitted_on(model):
    assert model.fps == 30.0
    # the start and seated are not voted where the lines are trusted (their events include
    # the arms'); without the lines, every boundary is
    assert set(model.voters) == set(VOTED_BOUNDARIES)
    assert set(model.voters_without_lines) == set(BOUNDARIES)
    assert set(model.offsets_s) == {d for names in DETECTORS.values() for d in names}
    assert set(model.tempo_reference_s) == {"rise", "sit", "bout", "turn"}
    # the labelled start lies some 3 rise durations before the rise (its pelvis from 20 % to
    # 80 % of the way up), standing under one after it; the turn's boundaries near its events;
    # the approach some 3 sitting-down durations before the pelvis is 80 % of the way down to
    # the seat, seated 2 after it is 20 % above it
    assert set(model.tempo_windows) == {"rise", "turn", "sit"}
    assert 2.0 < model.tempo_windows["rise"][0] < 4.0 and model.tempo_windows["rise"][1] < 1.0
    assert all(v < 0.5 for v in model.tempo_windows["turn"])
    assert 2.0 < model.tempo_windows["sit"][0] < 4.0 and 1.0 < model.tempo_windows["sit"][1] < 3.0
    # the trials' rates are over 0.3 s; over a longer window (noisier recordings) the events
    # made of rates are found earlier on the way up (the elbows', the trunk's and the head's
    # onsets), later on the way down (the seated ones but the wrists' rest, a position), by
    # a sixth of the window's extra length or less; the others do not move
    assert model.rate_window_s == pytest.approx(0.3)
    for d, k in model.window_shift.items():
        if d in ("elbows_move", "trunk_speeds_up", "head_speeds_up"):
            assert -0.25 < k < 0.0, d
        elif d in DETECTORS["seated"] and d != "wrists_rest":
            assert 0.0 < k < 0.25, d
        else:
            assert k == 0.0, d
    assert model.fitted_on["data"] == "tug_kinect_dev.npz"
    assert model.fitted_on["trials"] == 35
    assert len(model.fitted_on["sha256"]) == 64
    assert all(v.coef.shape == (len(CHANNELS) * len(LAGS_S),) for v in model.voters.values())
    # and the voters of recordings whose shoulder and hip lines are noise, without them
    assert set(model.voters_without_lines) == set(BOUNDARIES)
    assert all(v.coef.shape == (len(CHANNELS_WITHOUT_LINES) * len(LAGS_S),)
               for v in model.voters_without_lines.values())


def test_round_trip(model, tmp_path):
    path = tmp_path / "m.json"
    model.save(path)
    back = TugModel.load(path)
    assert back.offsets_s == pytest.approx(model.offsets_s, abs=1e-4)
    assert back.tempo_reference_s == pytest.approx(model.tempo_reference_s, abs=1e-4)
    assert back.window_shift == pytest.approx(model.window_shift, abs=1e-4)
    assert back.rate_window_s == pytest.approx(model.rate_window_s)
    for name, window in model.tempo_windows.items():
        assert back.tempo_windows[name] == pytest.approx(window, abs=1e-3)
    assert back.fitted_on == model.fitted_on
    for name, v in model.voters.items():
        np.testing.assert_allclose(back.voters[name].coef, v.coef, atol=1e-6)
        assert back.voters[name].radius_s == v.radius_s
    for name, v in model.voters_without_lines.items():
        np.testing.assert_allclose(back.voters_without_lines[name].coef, v.coef, atol=1e-6)
    assert not (tmp_path / "m.json.tmp").exists()


def _edit(data: dict, path: str, value: object) -> dict:
    out = json.loads(json.dumps(data))
    *keys, last = path.split(".")
    node = out
    for k in keys:
        node = node[k]
    if value is KeyError:
        del node[last]
    else:
        node[last] = value
    return out


@pytest.mark.parametrize(("path", "value", "message"), [
    ("format", "x", r"not a TUG model file \(format must be 'iaso-tug-model'\)"),
    ("version", 4, r"model version 4; this software reads version 6"),
    ("fps", -3, r"fps must be positive"),
    ("offsets_s", KeyError, r"missing or malformed field 'offsets_s'"),
    ("offsets_s.head_moves", "soon", r"missing or malformed field"),
    ("offsets_s.wobble", 0.1, r"offsets_s has unknown detector\(s\) \['wobble'\]"),
    ("tempo_reference_s.rise", 0.0, r"tempo_reference_s must give positive durations"),
    ("tempo_windows", KeyError, r"missing or malformed field 'tempo_windows'"),
    ("tempo_windows.rise", [1.0], r"missing or malformed field"),
    ("tempo_windows.rise", [1.0, -2.0], r"tempo_windows must give two durations .*\['rise'\]"),
    ("tempo_windows.walk", [1.0, 1.0], r"tempo_windows must give two durations .*\['walk'\]"),
    ("window_shift", KeyError, r"missing or malformed field 'window_shift'"),
    ("window_shift.wobble", 0.1, r"window_shift must give a number per detector; bad: "
                                 r"\['wobble'\]"),
    ("window_shift.head_settles", "late", r"missing or malformed field"),
    ("rate_window_s", 0.0, r"rate_window_s must be positive, got 0.0"),
    ("voters.channels", ["x"], r"voters: channels/lags_s differ"),
    ("voters.boundaries.lunch", {}, r"voters: boundaries must be named by"),
    ("voters_without_lines", KeyError, r"missing or malformed field 'voters_without_lines'"),
    ("voters_without_lines.channels", list(CHANNELS),
     r"voters_without_lines: channels/lags_s differ"),
    ("voters_without_lines.boundaries.seated.coef", [1.0],
     r"voters_without_lines\.boundaries\.seated: mean, scale and coef must be 117 finite"),
    ("voters.boundaries.standing.coef", [1.0],
     r"voters\.boundaries\.standing: mean, scale and coef must be 144 finite numbers"),
    ("voters.boundaries.standing.radius_s", -1,
     r"voters\.boundaries\.standing: intercept_s must be finite and radius_s positive"),
], ids=lambda x: x if isinstance(x, str) else None)
def test_malformed_fields_are_named(model, tmp_path, path, value, message):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(_edit(model.to_dict(), path, value)))
    with pytest.raises(ModelFileError, match=rf"^{bad}: {message}"):
        TugModel.load(bad)


def test_unreadable_files(tmp_path):
    with pytest.raises(ModelFileError, match=r"cannot read the TUG model"):
        TugModel.load(tmp_path / "missing.json")
    (tmp_path / "x.json").write_text("{")
    with pytest.raises(ModelFileError, match=r"x\.json: not valid JSON"):
        TugModel.load(tmp_path / "x.json")
    assert SHIPPED_MODEL.name == "tug_model.json"
    assert json.loads(SHIPPED_MODEL.read_text())["format"] == FORMAT
    assert json.loads(SHIPPED_MODEL.read_text())["version"] == VERSION


def test_an_event_found_over_a_longer_window_is_put_back():
    """A detector whose event moves 0.1 s later per second of window: found over 0.5 s
    instead of the model's 0.3 s, it is taken 0.02 s (0.6 frames at 30 fps) earlier; one
    found over the model's window, or without a shift, stays."""
    model = TugModel(30.0, window_shift={"height_settles": 0.1}, rate_window_s=0.3)
    assert model.event_shift_frames("height_settles", 0.5) == pytest.approx(0.6)
    assert model.event_shift_frames("height_settles", 0.3) == 0.0
    assert model.event_shift_frames("near_chair", 0.5) == 0.0
