"""k-nearest-neighbour classifier on standardized features, tolerant of NaN features.

A scikit-learn estimator (``check_estimator`` passes, `tests/classifier/test_knn_model.py`):
it always predicts one of the classes it was fitted on. Deciding that a pose shows too
little to be judged (``unknown``) is the temporal layer's (`classifier.evidence`).
"""

from __future__ import annotations

import warnings

import numpy as np
import numpy.typing as npt
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

FloatArray = npt.NDArray[np.float64]

#: The posture labels the shipped samples carry; ``UNKNOWN`` is never a class.
SITTING = "sitting"
STANDING = "standing"
UNKNOWN = "unknown"
CLASSES: tuple[str, str] = (SITTING, STANDING)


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
        if self.weights not in ("distance", "uniform"):
            raise ValueError(f"weights must be 'distance' or 'uniform', got {self.weights!r}")
        if not (isinstance(self.n_neighbors, (int, np.integer)) and self.n_neighbors >= 1):
            raise ValueError(f"n_neighbors must be a positive integer, got {self.n_neighbors!r}")
        X, y = validate_data(self, X, y, ensure_all_finite="allow-nan", dtype=np.float64)
        check_classification_targets(y)
        self.classes_, self.labels_ = np.unique(y, return_inverse=True)
        with warnings.catch_warnings():  # a feature no sample has: mean 0, scale 1
            warnings.simplefilter("ignore", RuntimeWarning)
            self.mean_ = np.nan_to_num(np.nanmean(X, axis=0))
            scale = np.nanstd(X, axis=0)
        self.scale_ = np.where(scale > 0, scale, 1.0)
        self.samples_ = (X - self.mean_) / self.scale_
        # forms of the samples for fast distances: NaN as 0 and its mask, squares, row norms
        self._filled = np.nan_to_num(self.samples_)
        self._present = (~np.isnan(self.samples_)).astype(np.float64)
        self._filled_sq = self._filled**2
        self._sq_norms = self._filled_sq.sum(axis=1)
        self._complete = bool(self._present.all())
        self._prior = np.bincount(self.labels_, minlength=len(self.classes_)) / len(y)
        self._class_rows = [np.flatnonzero(self.labels_ == c) for c in range(len(self.classes_))]
        return self

    def predict_proba(self, X: npt.ArrayLike) -> FloatArray:
        """Weighted share of each class among the ``n_neighbors`` nearest samples.

        X : array of shape (n_queries, n_features) -> ndarray of shape (n_queries,
        n_classes), columns as `classes_`, rows summing to 1.
        """
        return self._proba(self._squared_distances(self._standardized(X)))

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
        return self._class_distance(self._squared_distances(self._standardized(X)))

    def assess(self, X: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """`predict_proba` and `class_distance` from one distance computation (the live
        labeller wants both every frame)."""
        d2 = self._squared_distances(self._standardized(X))
        return self._proba(d2), self._class_distance(d2)

    def _proba(self, d2: FloatArray) -> FloatArray:
        k = min(self.n_neighbors, d2.shape[1])
        idx = np.argpartition(d2, k - 1, axis=1)[:, :k]
        d = np.sqrt(np.take_along_axis(d2, idx, axis=1))
        w = 1.0 / (d + 1e-6) if self.weights == "distance" else np.ones_like(d)
        w = np.where(np.isfinite(d), w, 0.0)
        votes = np.zeros((d2.shape[0], len(self.classes_)))
        np.add.at(votes, (np.arange(d2.shape[0])[:, None], self.labels_[idx]), w)
        total = votes.sum(axis=1, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(total > 0, votes / total, self._prior)

    def _class_distance(self, d2: FloatArray) -> FloatArray:
        out = np.empty((d2.shape[0], len(self.classes_)))
        for c, rows in enumerate(self._class_rows):
            k = min(self.n_neighbors, rows.size)
            out[:, c] = np.sqrt(np.partition(d2[:, rows], k - 1, axis=1)[:, :k]).mean(axis=1)
        return out

    def _standardized(self, X: npt.ArrayLike) -> FloatArray:
        check_is_fitted(self)
        if not (isinstance(X, np.ndarray) and X.dtype == np.float64 and X.ndim == 2
                and X.shape[0] and X.shape[1] == self.n_features_in_ and not np.isinf(X).any()):
            # anything but a plain float array as fit saw it: scikit-learn's checks (the live
            # labeller's one pose a frame skips their ~0.1 ms)
            X = validate_data(self, X, reset=False, ensure_all_finite="allow-nan",
                              dtype=np.float64)
        return (X - self.mean_) / self.scale_

    def _squared_distances(self, Z: FloatArray) -> FloatArray:
        """Squared distances (n_queries, n_samples) over the features both sides have,
        scaled to the full feature count (as scikit-learn's ``nan_euclidean``)."""
        if self._complete and not np.isnan(Z).any():  # the usual case: one product
            sq = (Z**2).sum(axis=1)[:, None] + self._sq_norms - 2.0 * Z @ self._filled.T
            return np.maximum(sq, 0.0)
        zq = np.nan_to_num(Z)
        mq = (~np.isnan(Z)).astype(np.float64)
        sq = (zq**2) @ self._present.T + mq @ self._filled_sq.T - 2.0 * zq @ self._filled.T
        both = mq @ self._present.T
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(both > 0, np.maximum(sq, 0.0) * (Z.shape[1] / both), np.inf)
