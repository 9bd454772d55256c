"""Held-out scores of the TUG analysis on labelled trials and on their variations.

Every score here is *held out*: the trials are split into folds (trial ``i`` in fold
``i mod K``; ``K`` = the number of trials leaves one trial out), a model is fitted on the
unchanged trials outside a fold (`analysis.training.fit_model`), and the fold's trials,
changed the ways real recordings differ (`analysis.variations.FAMILIES`), are analysed by
the whole `analysis.tug.analyse` as a user's recording would be: its time stamps, the given
up axis as a hint, dropped rows and all. Each recorded row's phase is scored against its
label (`analysis.evaluation.score`).

The *total time* of a trial is from its start to its seated boundary. Where the labels
hold no start (a recording cut mid-rise) the labelled total runs from the first frame, as
the analysis then reports a lower bound from the same frame; likewise at the end.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from analysis.errors import TugInputError
from analysis.evaluation import Score, boundary_frames, score
from analysis.model import TugModel
from analysis.segmentation import PHASE_CODE
from analysis.timebase import to_rows
from analysis.training import TrainingTrial, fit_model, training_trial
from analysis.tug import TugResult, analyse
from analysis.variations import Labelled

FloatArray = npt.NDArray[np.float64]


@dataclass
class FamilyScore:
    """Scores of one family over the trials analysed.

    ``score`` pools every row; ``incomplete`` counts trials that did not give exactly one
    complete trial; ``total_errors_s`` holds each trial's (reported - labelled) total
    time, NaN where none was reported; ``labelled_whole`` whether its labels hold both a
    start and a seated; ``tempo`` the tempo factor found per trial.
    """

    name: str
    score: Score
    incomplete: int = 0
    total_errors_s: list[float] = field(default_factory=list)
    labelled_whole: list[bool] = field(default_factory=list)
    tempo: list[float] = field(default_factory=list)


def total_change_s(changed: FamilyScore, unchanged: FamilyScore, speed: float = 1.0
                   ) -> FloatArray:
    """How far each trial's total time moved, against the labels, when it was changed:
    its total-time error changed minus its error unchanged, in the trial's own time (the
    changed error times ``speed``, how many times faster the family plays). The labels'
    own scatter (a labeller's start and seated conventions) is in both errors and cancels,
    so this measures the analysis alone: 0 when a stop, a tilt or a tempo moves the total
    exactly as it moves the labelled total. NaN where either gave no total or the changed
    labels lack a start or seated (a recording cut mid-rise: not the same total)."""
    e = np.asarray(changed.total_errors_s, float) * speed
    e[~np.asarray(changed.labelled_whole, bool)] = np.nan
    return e - np.asarray(unchanged.total_errors_s, float)


def labelled_total_s(rec: Labelled) -> float:
    """Labelled start to labelled seated (first / last frame where a label is missing)."""
    b = boundary_frames(rec.labels)
    start = rec.time_s[b["start"]] if "start" in b else rec.time_s[0]
    end = rec.time_s[b["seated"]] if "seated" in b else rec.time_s[-1] + 1.0 / rec.fps
    return float(end - start)


def labelled_whole(rec: Labelled) -> bool:
    """Whether the labels hold both a start and a seated boundary."""
    return {"start", "seated"} <= set(boundary_frames(rec.labels))


def reported_total_s(result: TugResult) -> float:
    """Total time of the recording's only trial (NaN when none or several)."""
    trials = result.segmentation.trials
    if len(trials) != 1:
        return float("nan")
    b = trials[0].boundaries
    if b["start"] is None or b["seated"] is None:
        return float("nan")
    return (b["seated"] - b["start"]) / result.timebase.fps


def row_codes(result: TugResult) -> npt.NDArray[np.int64]:
    """Phase code of every recorded row (its grid frame's)."""
    return np.asarray(to_rows(result.segmentation.codes, result.timebase), dtype=np.int64)


def fold_models(trials: Sequence[TrainingTrial], folds: int, fps: float
                ) -> list[TugModel]:
    """Per fold ``k``, the model fitted on the trials outside it."""
    n = len(trials)
    return [fit_model([trials[i] for i in range(n) if i % folds != k], fps)
            for k in range(folds)]


def score_family(name: str, change: Callable[[Labelled, int], Labelled],
                 recs: Sequence[Labelled], models: Sequence[TugModel], folds: int,
                 up_hint: str | None, indices: Sequence[int] | None = None) -> FamilyScore:
    """Held-out score of one family: trial ``i`` (of ``indices``, default all) changed by
    ``change(rec, i)`` and analysed with ``models[i % folds]``."""
    preds, labels, times = [], [], []
    fs = FamilyScore(name, Score({}, {}, {}))
    for i in indices if indices is not None else range(len(recs)):
        rec = change(recs[i], i)
        labels.append(rec.labels)
        times.append(rec.time_s)
        fs.labelled_whole.append(labelled_whole(rec))
        try:
            res = analyse(rec.points, rec.time_s, up_hint, models[i % folds], rec.name)
        except TugInputError:
            preds.append(np.full(len(rec.labels), PHASE_CODE["unlabelled"]))
            fs.incomplete += 1
            fs.total_errors_s.append(float("nan"))
            continue
        preds.append(row_codes(res))
        trials = res.segmentation.trials
        fs.incomplete += int(not (len(trials) == 1 and trials[0].complete))
        fs.total_errors_s.append(reported_total_s(res) - labelled_total_s(rec))
        fs.tempo.append(res.canonical.tempo)
    fs.score = score(preds, labels, recs[0].fps, times)
    return fs


def prepare_trials(recs: Sequence[Labelled], fps: float, up_hint: str | None
                   ) -> list[TrainingTrial]:
    """The training form of every labelled trial (`analysis.training.training_trial`)."""
    return [training_trial(r, fps, up_hint) for r in recs]
