"""Fitting the TUG model on labelled trials (pure numpy).

`fit_model` brings every labelled trial to the model's terms (`analysis.tug.prepare` and
`analysis.canonical`: the model's frame rate, levelled, stops set aside, the reference
tempo) and learns, on those canonical trials:

1. the reference durations of the rise, the sitting down and the whole trial
   (`analysis.tempo`): the medians over the trials, measured before any tempo is applied,
   and the windows around the rise, the turn and the sitting down that a movement of its
   own tempo is played over (`tempo_windows`);
2. the detector offsets: per detector, the median of (labelled boundary - event), seconds
   (`analysis.evaluation.tune_offsets`);
3. how far each detector's event moves per second of longer derivative window
   (`window_shift`: what a noisy recording's longer window does to it);
4. the boundary voters (`analysis.voting`), on the frames around each labelled boundary,
   with every channel and without the line channels (`analysis.channels.without_lines`).

Held-out scores come from fitting on the training trials of a split only
(``scripts/evaluate_tug.py --kfold``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import numpy.typing as npt

from analysis.canonical import Canonical, at_model_tempo, compressed_spans, set_aside_pauses
from analysis.channels import bout_channels, channels, without_lines
from analysis.evaluation import boundary_frames, tune_offsets
from analysis.events import BOUNDARIES, DETECTORS, Bout, detect_events
from analysis.features import TugSignals, compute_signals
from analysis.model import WINDOW_BOUNDARIES, TugModel
from analysis.segmentation import Params, find_bouts
from analysis.signals import MAX_RATE_WINDOW_S
from analysis.tempo import MOVEMENTS, OWN_ONLY, Span, durations_of
from analysis.tug import UP, Prepared, prepare
from analysis.variations import Labelled
from analysis.voting import VOTED_BOUNDARIES, Voter, fit_voter

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class TrainingTrial:
    """A labelled trial on the model's grid, levelled: ``prepared``, the label of each
    grid frame (``grid_labels``, shape (F,)), the grid frames ``kept`` out of pauses and
    the ``pauses`` (F,), the ``spans`` of its movements (in kept frames) at its own
    tempo."""

    prepared: Prepared
    grid_labels: npt.NDArray[np.int64]
    kept: npt.NDArray[np.int64]
    pauses: npt.NDArray[np.bool_]
    spans: list[Span]

    @property
    def durations_s(self) -> dict[str, float]:
        """Median duration of each movement of ``spans`` (`analysis.tempo.durations_of`)."""
        return durations_of(self.spans, self.prepared.timebase.fps)


def training_trial(rec: Labelled, fps: float, up_hint: str | None = None,
                   params: Params | None = None) -> TrainingTrial:
    """A labelled recording made ready for fitting at ``fps``."""
    where = rec.name or "trial"
    prep = prepare(rec.points, rec.time_s, up_hint, fps, where)
    up = UP
    _, kept, pauses = set_aside_pauses(prep.points, up, fps, where)
    spans = compressed_spans(prep.points[kept], up, fps, where, params)
    return TrainingTrial(prep, rec.labels[prep.grid_rows], kept, pauses, spans)


def tempo_reference(trials: Sequence[TrainingTrial]) -> dict[str, float]:
    """Median duration of each movement over the trials in which it was timed."""
    out = {}
    for m in MOVEMENTS + OWN_ONLY:
        d = [t.durations_s[m] for t in trials if m in t.durations_s]
        if d:
            out[m] = float(np.median(d))
    return out


def tempo_windows(trials: Sequence[TrainingTrial]) -> dict[str, tuple[float, float]]:
    """Per windowed movement, the median distances (in durations of the movement) from its
    labelled first boundary to it and from it to its labelled second boundary, over the
    trials in which both are labelled and the movement timed; at least 0."""
    found: dict[str, list[tuple[float, float]]] = {m: [] for m in WINDOW_BOUNDARIES}
    for t in trials:
        truth = boundary_frames(t.grid_labels[t.kept])
        for name, a, b, _ in t.spans:
            first, second = WINDOW_BOUNDARIES.get(name, (None, None))
            if first in truth and second in truth:
                found[name].append(((a - truth[first]) / (b - a),
                                    (truth[second] - b) / (b - a)))
    return {m: (max(0.0, float(np.median([v[0] for v in d]))),
                max(0.0, float(np.median([v[1] for v in d]))))
            for m, d in found.items() if d}


def canonical_trial(trial: TrainingTrial, model: TugModel) -> Canonical:
    """A training trial in the terms of ``model`` (its tempo, and each movement's own
    where it differs)."""
    return at_model_tempo(trial.prepared.points, trial.kept, trial.pauses, trial.spans, model)


def canonical_signals(trial: TrainingTrial, model: TugModel
                      ) -> tuple[Canonical, TugSignals, npt.NDArray[np.int64]]:
    """A training trial in the terms of ``model`` (its tempo), its signals and its
    labels."""
    canon = canonical_trial(trial, model)
    sig = compute_signals(canon.points, UP, model.fps, "trial", canon.jitter_m)
    return canon, sig, canon.labels(trial.grid_labels)


def window_shift(canon: Sequence[tuple[Canonical, TugSignals, Bout | None, dict[str, float]]],
                 params: Params) -> tuple[dict[str, float], float]:
    """Per detector, the median over the trials of how far its event moves (seconds) per
    second of derivative window when the rates are taken over `MAX_RATE_WINDOW_S` instead
    of the trial's own window; and the trials' window (median), seconds. ``canon`` holds
    per trial its canonical form, signals, first bout and events. The trials' pose is the
    same, only the window differs: this is what the window alone does to each event
    (nothing for the ones not made of rates)."""
    found: dict[str, list[float]] = {}
    for c, sig, bout, near in canon:
        dw = MAX_RATE_WINDOW_S - sig.rate_window_s
        if bout is None or dw <= 0:
            continue
        wide = compute_signals(c.points, UP, sig.fps, "trial", c.jitter_m, MAX_RATE_WINDOW_S)
        far = detect_events(wide, bout, params.thresholds)
        for d, f in near.items():
            if np.isfinite(f) and np.isfinite(far.get(d, np.nan)):
                found.setdefault(d, []).append((far[d] - f) / sig.fps / dw)
    shift = {d: float(np.median(v)) for d, v in found.items()}
    return shift, float(np.median([sig.rate_window_s for _, sig, _, _ in canon]))


def _first_bout_channels(sig: TugSignals, params: Params) -> FloatArray:
    bouts = find_bouts(sig, params)
    return bout_channels(sig, bouts[0]) if bouts else channels(sig)


def fit_voters(chans: Sequence[FloatArray], truths: Sequence[dict[str, int]], fps: float,
               names: Sequence[str] = VOTED_BOUNDARIES) -> dict[str, Voter]:
    """One voter per boundary of ``names`` labelled in at least two trials."""
    out = {}
    for name in names:
        idx = [i for i, t in enumerate(truths) if name in t]
        if len(idx) >= 2:
            out[name] = fit_voter([chans[i] for i in idx], [truths[i][name] for i in idx], fps)
    return out


def fit_model(trials: Sequence[TrainingTrial], fps: float, params: Params | None = None,
              fitted_on: dict[str, Any] | None = None, voters: bool = True,
              tempo: bool = True) -> TugModel:
    """The TUG model fitted on training trials (one labelled trial each).

    Parameters
    ----------
    trials : from `training_trial`, at ``fps``.
    fps : the model's frame rate.
    params : segmentation settings used while fitting.
    fitted_on : what the trials are, recorded in the model file.
    voters : fit the voters (else offsets and tempo only).
    tempo : bring the trials to a reference tempo (else they are taken as they are).
    """
    if len(trials) < 2:
        raise ValueError(f"{len(trials)} training trial(s); at least 2 needed")
    params = params or Params()
    model = TugModel(fps, tempo_reference_s=tempo_reference(trials) if tempo else {},
                     tempo_windows=tempo_windows(trials) if tempo else {})
    full = []
    for t in trials:
        c, sig, lab = canonical_signals(t, model)
        bouts = find_bouts(sig, params)
        found = detect_events(sig, bouts[0], params.thresholds) if bouts else {}
        full.append((c, sig, bouts[0] if bouts else None, found, lab))
    shift, window = window_shift([f[:4] for f in full], params)
    model = replace(model, window_shift=shift, rate_window_s=window)
    canon = [(sig, lab) for _, sig, _, _, lab in full]
    events = [model.shift_events(found, sig.rate_window_s) for _, sig, _, found, _ in full]
    offsets = tune_offsets(events, [lab for _, lab in canon], DETECTORS, fps)
    model = replace(model, offsets_s=offsets,
                    fitted_on=dict(fitted_on or {}, trials=len(trials)))
    if voters:
        chans = [_first_bout_channels(sig, params) for sig, _ in canon]
        truths = [boundary_frames(lab) for _, lab in canon]
        model = replace(model, voters=fit_voters(chans, truths, fps),
                        voters_without_lines=fit_voters([without_lines(c) for c in chans],
                                                        truths, fps, BOUNDARIES))
    return model
