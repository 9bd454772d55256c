"""Fitting the learned parts of the TUG segmentation on labelled trials (pure numpy).

Two things are learned, both small and inspectable: the detector offsets (the labelling
convention, `analysis.evaluation.tune_offsets`) and the boundary templates with their
weights (`analysis.alignment`). A template's weight is chosen by an inner k-fold
cross-validation on the training trials only: offsets and templates fitted on the other
inner folds place the boundaries of each inner fold, and the weight in `WEIGHTS` with the
smallest mean error wins (the aligned frame first corrected by its median lag behind the
label, ``shift``); it stays 0 unless alignment beats the rules by at least
``min_gain_frames`` and by two standard errors of the per-trial gains (a boundary
where the gain is noise keeps the rules). Held-out scores come from calling `fit_params`
on the training trials of an outer split (``scripts/evaluate_tug.py --kfold``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np
import numpy.typing as npt

from analysis.alignment import Template, align, channels, fit_template
from analysis.evaluation import boundary_frames, tune_params
from analysis.events import BOUNDARIES, detect_events
from analysis.features import TugSignals
from analysis.segmentation import Params, combine, find_bouts

FloatArray = npt.NDArray[np.float64]
#: Candidate template weights.
WEIGHTS = (0.0, 0.25, 0.5, 0.75, 1.0)
#: Boundaries that may use a template. The others keep the rules: on the Kinect trials
#: their inner-CV gains were small and unstable from split to split (a turn-end template
#: picked on 17 trials cost 1.3 points of frame accuracy on the other 18), while the
#: rise onset, a shape (head forward and down, trunk pitch rate up) more than one
#: threshold crossing, gained in every split.
TEMPLATE_BOUNDARIES = ("start",)


def rule_boundaries(sig: TugSignals, params: Params) -> dict[str, int | None]:
    """Boundaries of the first bout by the rules alone (no templates)."""
    bouts = find_bouts(sig, params)
    if not bouts:
        return {b: None for b in BOUNDARIES}
    return combine(detect_events(sig, bouts[0], params.thresholds), params, sig.fps)


def fit_templates(chans: Sequence[FloatArray], truths: Sequence[dict[str, int]],
                  half_window: int = 20, search: int = 15) -> dict[str, Template]:
    """One template (weight 1, shift 0) per boundary labelled in at least two trials."""
    out = {}
    for name in BOUNDARIES:
        idx = [i for i, t in enumerate(truths) if name in t]
        if len(idx) >= 2:
            out[name] = fit_template([chans[i] for i in idx], [truths[i][name] for i in idx],
                                     half_window, search)
    return out


def _inner_alignments(signals: Sequence[TugSignals], labels: Sequence[npt.ArrayLike],
                      chans: Sequence[FloatArray], truths: Sequence[dict[str, int]],
                      folds: int, base: Params) -> dict[str, FloatArray]:
    """Per boundary, rows of (aligned frame, rule frame, labelled frame) of every trial,
    each placed by offsets and templates fitted on the other inner folds; shape (T, 3)."""
    rows: dict[str, list[tuple[int, int, int]]] = {b: [] for b in BOUNDARIES}
    n = len(signals)
    for k in range(folds):
        test = list(range(k, n, folds))
        train = [i for i in range(n) if i % folds != k]
        params = tune_params([signals[i] for i in train], [labels[i] for i in train],
                             replace(base, templates={}))
        temps = fit_templates([chans[i] for i in train], [truths[i] for i in train])
        for i in test:
            rules = rule_boundaries(signals[i], params)
            for name, t in temps.items():
                f, truth = rules.get(name), truths[i].get(name)
                if f is not None and truth is not None:
                    rows[name].append((align(t, chans[i], f), f, truth))
    return {b: np.asarray(r, dtype=float).reshape(-1, 3) for b, r in rows.items()}


def _choose(rows: FloatArray, min_gain_frames: float) -> tuple[float, int]:
    """(weight, shift in frames) of one boundary from its inner-fold rows: the weight
    with the smallest mean |error|, kept only when its gain over the rules is at least
    ``min_gain_frames`` and two standard errors of the paired per-trial gains."""
    if len(rows) < 3:
        return 0.0, 0
    aligned, rule, truth = rows.T
    shift = round(float(np.median(truth - aligned)))
    err = np.array([np.abs(np.round(w * (aligned + shift) + (1 - w) * rule) - truth)
                    for w in WEIGHTS])
    best = int(np.argmin(err.mean(axis=1)))
    gain = err[0] - err[best]
    needed = max(min_gain_frames, 1 * float(gain.std(ddof=1)) / np.sqrt(len(gain)))
    return (WEIGHTS[best], shift) if gain.mean() >= needed else (0.0, 0)


def fit_params(signals: Sequence[TugSignals], labels: Sequence[npt.ArrayLike],
               base: Params | None = None, inner_folds: int = 5,
               min_gain_frames: float = 0.25,
               boundaries: tuple[str, ...] = TEMPLATE_BOUNDARIES) -> Params:
    """`Params` with offsets, templates and template weights fitted on labelled
    single-trial recordings.

    Parameters
    ----------
    signals : per trial, its `TugSignals`.
    labels : per trial, label codes of shape (N_i,) (see `analysis.evaluation`).
    base : Params, optional
        Thresholds and other settings kept.
    inner_folds : int
        Folds (by trial) of the cross-validation that picks the template weights.
    min_gain_frames : float
        Mean gain over the rules (frames) below which a boundary keeps weight 0.
    boundaries : tuple of str
        Boundaries that may use a template (default `TEMPLATE_BOUNDARIES`).
    """
    if len(signals) != len(labels) or len(signals) < 2 * inner_folds:
        raise ValueError(f"{len(signals)} trials for {len(labels)} labels; at least "
                         f"{2 * inner_folds} needed for {inner_folds} inner folds")
    base = base or Params()
    chans = [channels(s) for s in signals]
    truths = [boundary_frames(lab) for lab in labels]
    rows = _inner_alignments(signals, labels, chans, truths, inner_folds, base)
    chosen = {name: _choose(r, min_gain_frames) if name in boundaries else (0.0, 0)
              for name, r in rows.items()}
    params = tune_params(signals, labels, replace(base, templates={}))
    temps = fit_templates(chans, truths)
    return replace(params, templates={
        k: replace(t, weight=chosen[k][0], shift=chosen[k][1])
        for k, t in temps.items() if chosen[k][0] > 0})
