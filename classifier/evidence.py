"""What the temporal layer reads of the k-NN for each frame, and when it abstains.

A pose with fewer than `MIN_FEATURES` features, or without the thigh inclination (the most
telling one, `REQUIRED_FEATURE`), is not put to the classifier: its evidence is NaN, which
`classifier.temporal` and `classifier.causal` hold through and, past ``lost_after_s``, turn
into ``unknown``. The estimator itself (`classifier.knn.PostureKNN`) always answers.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from classifier.features import FEATURE_NAMES
from classifier.neighbours import CLASSES, SITTING, STANDING

if TYPE_CHECKING:  # the estimator imports scikit-learn; a live take uses `Neighbours`
    from classifier.knn import PostureKNN

FloatArray = npt.NDArray[np.float64]

#: Fewest features a pose needs to be classified.
MIN_FEATURES = 3
#: Column every classified pose must have.
REQUIRED_FEATURE = FEATURE_NAMES.index("thigh_inclination_deg")


def usable(features: npt.ArrayLike) -> npt.NDArray[np.bool_]:
    """features (N, n_features) -> (N,): whether each pose shows enough to be classified."""
    present = ~np.isnan(np.atleast_2d(np.asarray(features, dtype=np.float64)))
    return (present.sum(axis=1) >= MIN_FEATURES) & present[:, REQUIRED_FEATURE]


def posture_evidence(model: PostureKNN, features: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Standing probability and per-class typicality of each pose.

    Parameters
    ----------
    model : PostureKNN
        Fitted on ``sitting`` / ``standing`` samples.
    features : array of shape (N, n_features)

    Returns
    -------
    p_standing : ndarray of shape (N,)
        Weighted share of standing among the nearest samples, in [0, 1]; NaN where the pose
        is not `usable`.
    class_distance : ndarray of shape (N, 2)
        Mean standardized distance to the nearest sitting (column 0) and standing (column 1)
        samples (`PostureKNN.class_distance`); NaN where not `usable`.
    """
    X = np.atleast_2d(np.asarray(features, dtype=np.float64))
    if list(model.classes_) != list(CLASSES):
        raise ValueError(f"a posture model has the classes {SITTING} and {STANDING}, got "
                         f"{', '.join(map(str, model.classes_))}")
    p = np.full(X.shape[0], np.nan)
    dist = np.full((X.shape[0], 2), np.nan)
    ok = usable(X)
    if ok.any():
        proba, dist[ok] = model.assess(X[ok])
        p[ok] = proba[:, 1]
    return p, dist
