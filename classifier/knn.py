"""k-nearest-neighbour classifier on standardized features, tolerant of NaN features.

A scikit-learn estimator (``check_estimator`` passes, `tests/classifier/test_knn_model.py`):
it always predicts one of the classes it was fitted on. Deciding that a pose shows too
little to be judged (``unknown``) is the temporal layer's (`classifier.evidence`). The
arithmetic is `classifier.neighbours.Neighbours`, which a live take uses without
scikit-learn.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

from classifier.neighbours import CLASSES, SITTING, STANDING, UNKNOWN, Neighbours

__all__ = ["CLASSES", "SITTING", "STANDING", "UNKNOWN", "PostureKNN"]
FloatArray = npt.NDArray[np.float64]


class PostureKNN(ClassifierMixin, BaseEstimator):
    """Distance-weighted k-NN over standardized features.

    Distances use only the features present in both the query and the sample (scaled up to
    the full feature count, as scikit-learn's ``nan_euclidean`` does), so a pose with one leg
    hidden is still compared fairly. A query sharing no feature with any sample gets the
    classes' shares of the training samples.

    Parameters
    ----------
    n_neighbors : int, default 9
        Neighbours voting for each query.
    weights : {"distance", "uniform"}, default "distance"
        Vote weight: inverse distance, or equal.

    Attributes
    ----------
    classes_ : ndarray of shape (n_classes,)
        The labels seen in ``fit``, sorted (``["sitting", "standing"]`` for posture).
    mean_ : ndarray of shape (n_features,)
    scale_ : ndarray of shape (n_features,)
        Standardization of each feature, from the training samples (NaN ignored).
    samples_ : ndarray of shape (n_samples, n_features)
        Standardized training samples (NaN where a feature was missing).
    labels_ : ndarray of shape (n_samples,), int
        Each sample's index in ``classes_``.
    n_features_in_ : int
    """

    def __init__(self, *, n_neighbors: int = 9, weights: str = "distance") -> None:
        self.n_neighbors = n_neighbors
        self.weights = weights

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = True
        return tags

    def fit(self, X: npt.ArrayLike, y: npt.ArrayLike) -> PostureKNN:
        """Learn from samples.

        Parameters
        ----------
        X : array of shape (n_samples, n_features)
            Features (NaN allowed).
        y : array of shape (n_samples,)
            Class labels (``"sitting"`` or ``"standing"`` for posture).

        Returns
        -------
        self : PostureKNN
        """
        nb = Neighbours(n_neighbors=self.n_neighbors, weights=self.weights)  # checks them
        X, y = validate_data(self, X, y, ensure_all_finite="allow-nan", dtype=np.float64)
        check_classification_targets(y)
        self._nb = nb.fit(X, y)
        self.classes_, self.labels_ = nb.classes_, nb.labels_
        self.mean_, self.scale_, self.samples_ = nb.mean_, nb.scale_, nb.samples_
        return self

    def predict_proba(self, X: npt.ArrayLike) -> FloatArray:
        """Weighted share of each class among the ``n_neighbors`` nearest samples.

        X : array of shape (n_queries, n_features) -> ndarray of shape (n_queries,
        n_classes), columns as `classes_`, rows summing to 1.
        """
        Z = self._standardized(X)  # first: it says when the estimator is not fitted
        return self._nb.scored(Z, self._nb.proba)[0]

    def predict(self, X: npt.ArrayLike) -> npt.NDArray:
        """The most probable class of each query, shape (n_queries,)."""
        proba = self.predict_proba(X)
        return self.classes_[np.argmax(proba, axis=1)]

    def class_distance(self, X: npt.ArrayLike) -> FloatArray:
        """How typical each query is of each class: the mean standardized distance to its
        ``n_neighbors`` nearest samples of that class.

        X : array of shape (n_queries, n_features) -> ndarray of shape (n_queries,
        n_classes), columns as `classes_`; inf where a query shares no feature with them.
        """
        Z = self._standardized(X)
        return self._nb.scored(Z, self._nb.class_distance)[0]

    def assess(self, X: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """`predict_proba` and `class_distance` from one distance computation (the live
        labeller wants both every frame)."""
        Z = self._standardized(X)
        proba, dist = self._nb.scored(Z, self._nb.proba, self._nb.class_distance)
        return proba, dist

    def _standardized(self, X: npt.ArrayLike) -> FloatArray:
        check_is_fitted(self)
        if not (isinstance(X, np.ndarray) and X.dtype == np.float64 and X.ndim == 2
                and X.shape[0] and X.shape[1] == self.n_features_in_ and not np.isinf(X).any()):
            # anything but a plain float array as fit saw it: scikit-learn's checks (the live
            # labeller's one pose a frame skips their ~0.1 ms)
            X = validate_data(self, X, reset=False, ensure_all_finite="allow-nan",
                              dtype=np.float64)
        return self._nb.standardized(X)
