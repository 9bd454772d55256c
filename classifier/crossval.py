"""Cross-validated scoring on labelled recordings: no frame is scored by a model that saw it.

* `leave_one_recording_out`: each recording scored by a model fitted without its rows (the
  Kinect TUG trials).
* `leave_transition_out`: one long recording (the office video) cut at the middle of the
  segments between its labelled transitions; each piece, holding one transition, is scored by
  a model fitted without the recording's rows from that transition's two neighbouring
  segments (the frames it is scored on).

With ``body=True`` the delays are measured from the middle of the body's vertical movement
(`classifier.movement.pelvis_middles`) instead of the middle of the labelled transition.
"""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import numpy.typing as npt

from classifier.datasets import Recording
from classifier.evaluation import Evaluation, combine, evaluate, find_transitions
from classifier.features import FEATURE_NAMES, posture_features
from classifier.labelling import label_recording
from classifier.model import SampleTable, train
from classifier.movement import pelvis_middles
from classifier.temporal import StabilityParams

_PELVIS = FEATURE_NAMES.index("pelvis_height")


def body_middles(rec: Recording) -> dict[int, float]:
    """Middle of the pelvis movement in each of ``rec``'s transitions (see the notes)."""
    pelvis = posture_features(rec.points, rec.up_axis)[:, _PELVIS]
    return pelvis_middles(rec.truth, pelvis, rec.fps)


def score(rec: Recording, samples: SampleTable, *, offline: bool,
          params: StabilityParams | None = None, body: bool = False) -> Evaluation:
    """Label ``rec`` with a model fitted on ``samples`` and score it against its truth."""
    labels, _ = label_recording(rec.points, rec.t_s, rec.up_axis, train(samples),
                                offline=offline, params=params)
    return evaluate(rec.truth, labels, rec.fps, body_middles(rec) if body else None)


def leave_one_recording_out_labels(
    recs: list[Recording], samples: SampleTable, *, offline: bool,
    params: StabilityParams | None = None,
) -> list[npt.NDArray[np.str_]]:
    """Labels of each recording by a model fitted without its own sample rows."""
    return [label_recording(r.points, r.t_s, r.up_axis,
                            train(samples.subset(samples.recording != r.name)),
                            offline=offline, params=params)[0] for r in recs]


def leave_one_recording_out(recs: list[Recording], samples: SampleTable, *, offline: bool,
                            params: StabilityParams | None = None,
                            body: bool = False) -> list[Evaluation]:
    """One evaluation per recording, its own sample rows left out of training."""
    labels = leave_one_recording_out_labels(recs, samples, offline=offline, params=params)
    return [evaluate(r.truth, lab, r.fps, body_middles(r) if body else None)
            for r, lab in zip(recs, labels, strict=True)]


def leave_transition_out(rec: Recording, samples: SampleTable, *, offline: bool,
                         params: StabilityParams | None = None,
                         body: bool = False) -> Evaluation:
    """Pooled evaluation of ``rec`` piece by piece (see the module notes)."""
    trans = find_transitions(rec.truth)
    n = len(rec.truth)
    mine = samples.recording == rec.name
    middles = body_middles(rec) if body else None
    cuts = [0] + [(a.last + 1 + b.first) // 2 for a, b in pairwise(trans)] + [n]
    out = []
    for j, _ in enumerate(trans):
        seg_lo = trans[j - 1].last + 1 if j > 0 else 0
        seg_hi = trans[j + 1].first - 1 if j + 1 < len(trans) else n - 1
        lo, hi = cuts[j], cuts[j + 1] - 1
        seen = mine & (samples.frame >= seg_lo) & (samples.frame <= seg_hi)
        model = train(samples.subset(~seen))
        labels, _ = label_recording(rec.points, rec.t_s, rec.up_axis, model, offline=offline,
                                    params=params)
        piece = None if middles is None else {k - lo: v - lo for k, v in middles.items()}
        out.append(evaluate(rec.truth[lo: hi + 1], labels[lo: hi + 1], rec.fps, piece))
    if not out:
        return score(rec, samples.subset(~mine), offline=offline, params=params, body=body)
    return combine(out)
