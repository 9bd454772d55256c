"""Posture labels for a whole recording, live (causal) or offline."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from classifier.causal import CausalLabeller
from classifier.evidence import posture_evidence
from classifier.features import posture_features
from classifier.temporal import StabilityParams, stabilize_offline
from iaso.progress import Report, no_progress

if TYPE_CHECKING:  # the estimator imports scikit-learn; a live take uses `Neighbours`
    from classifier.knn import PostureKNN


def label_recording(
    points: npt.ArrayLike, t_s: npt.ArrayLike, up_axis: str, model: PostureKNN, *,
    offline: bool = True, params: StabilityParams | None = None,
    progress: Report | None = None,
) -> tuple[npt.NDArray[np.str_], npt.NDArray[np.float64]]:
    """Sitting/standing/unknown label and confidence for every frame.

    Parameters
    ----------
    points : array of shape (N, 33, 3)
        3D poses (any metric frame), NaN where missing.
    t_s : array of shape (N,)
        Increasing frame times in seconds.
    up_axis : str
        Up axis of ``points`` (``+z``, ``-y``, ...).
    model : PostureKNN
        Fitted classifier.
    offline : bool, default True
        Non-causal smoothing with switches placed without lag; False reproduces the live
        labels `classifier.live.LivePostureClassifier` gives.
    progress : `iaso.progress.Report`, optional
        Told of the frames labelled (the live labeller goes frame by frame).

    Returns
    -------
    labels : ndarray of shape (N,), str
    confidence : ndarray of shape (N,)
    """
    t = np.asarray(t_s, dtype=np.float64)
    features = posture_features(points, up_axis)
    p, dist = posture_evidence(model, features)
    if offline:
        return stabilize_offline(p, t, dist, params)
    machine = CausalLabeller(model, params)
    report = progress or no_progress
    out = []
    for i in range(len(p)):
        out.append(machine.update(features[i], float(p[i]), dist[i], float(t[i])))
        if i % 256 == 255 or i == len(p) - 1:
            report(i + 1, len(p), "posture (live labeller)")
    labels = np.array([lab for lab, _ in out], dtype="<U8")
    return labels, np.array([c for _, c in out], dtype=np.float64)
