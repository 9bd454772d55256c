"""The posture classifier's arithmetic, without scikit-learn: distance-weighted k-NN over
standardized features, tolerant of NaN features.

`classifier.knn.PostureKNN` is the scikit-learn estimator (its checks, conventions and
validation) around this; a live take uses `Neighbours` itself, because importing
scikit-learn takes more than a second of the interpreter (measured 2.9 s of CPU on the
loaded development machine), which a live take would spend while its first frames are
estimated. Both answer the same to the last bit: the estimator calls this.
"""

from __future__ import annotations

import warnings

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

#: The posture labels the shipped samples carry; ``UNKNOWN`` is never a class.
SITTING = "sitting"
STANDING = "standing"
UNKNOWN = "unknown"
CLASSES: tuple[str, str] = (SITTING, STANDING)
WEIGHTS = ("distance", "uniform")
#: Queries whose distances to every sample are held at once. A whole recording's (queries,
#: samples) matrices would grow with it: 23 kB a query and several alive at once with the
#: shipped 2,870 samples, 0.1 MB a frame of ``iaso classify`` and ``iaso process``.
QUERY_CHUNK = 256


class Neighbours:
    """Distance-weighted k-NN over standardized features (see `classifier.knn.PostureKNN`
    for the method); `fit` expects a float array (n_samples, n_features) and labels.

    Attributes after `fit`: ``classes_`` (sorted labels), ``labels_`` (each sample's index
    in ``classes_``), ``mean_``, ``scale_`` (standardization, NaN ignored), ``samples_``
    (standardized, NaN where a feature was missing), ``n_features_in_``.
    """

    def __init__(self, *, n_neighbors: int = 9, weights: str = "distance") -> None:
        if weights not in WEIGHTS:
            raise ValueError(f"weights must be 'distance' or 'uniform', got {weights!r}")
        if not (isinstance(n_neighbors, (int, np.integer)) and n_neighbors >= 1):
            raise ValueError(f"n_neighbors must be a positive integer, got {n_neighbors!r}")
        self.n_neighbors, self.weights = n_neighbors, weights

    def fit(self, X: FloatArray, y: npt.ArrayLike) -> Neighbours:
        X = np.asarray(X, dtype=np.float64)
        y = np.asarray(y)
        if X.ndim != 2 or y.shape != (X.shape[0],) or not X.shape[0]:
            raise ValueError(f"fit needs X (n, features) and y (n,), got {X.shape}, {y.shape}")
        self.classes_, self.labels_ = np.unique(y, return_inverse=True)
        self.n_features_in_ = X.shape[1]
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

    def predict_proba(self, X: FloatArray) -> FloatArray:
        """Weighted share of each class among the ``n_neighbors`` nearest samples, shape
        (n_queries, n_classes)."""
        return self.scored(self.standardized(X), self.proba)[0]

    def assess(self, X: FloatArray) -> tuple[FloatArray, FloatArray]:
        """`predict_proba` and `class_distance` from one distance computation."""
        proba, dist = self.scored(self.standardized(X), self.proba, self.class_distance)
        return proba, dist

    def scored(self, Z: FloatArray, *scores) -> list[FloatArray]:
        """Each of ``scores`` (squared distances (n, n_samples) -> (n, n_classes)) of every
        standardized query ``Z`` (n_queries, n_features), from the distances of
        `QUERY_CHUNK` queries at a time."""
        # one arithmetic for all the queries, as when they were done at once
        complete = self._complete and not np.isnan(Z).any()
        out = [np.empty((Z.shape[0], len(self.classes_))) for _ in scores]
        for lo in range(0, Z.shape[0], QUERY_CHUNK):
            d2 = self.squared_distances(Z[lo:lo + QUERY_CHUNK], complete)
            for o, score in zip(out, scores, strict=True):
                o[lo:lo + d2.shape[0]] = score(d2)
        return out

    def standardized(self, X: FloatArray) -> FloatArray:
        return (np.asarray(X, dtype=np.float64) - self.mean_) / self.scale_

    def proba(self, d2: FloatArray) -> FloatArray:
        """Class shares of the nearest samples from squared distances (n_queries, n_samples)."""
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

    def class_distance(self, d2: FloatArray) -> FloatArray:
        """Mean standardized distance to the ``n_neighbors`` nearest samples of each class
        (n_queries, n_classes); inf where a query shares no feature with them."""
        out = np.empty((d2.shape[0], len(self.classes_)))
        for c, rows in enumerate(self._class_rows):
            k = min(self.n_neighbors, rows.size)
            out[:, c] = np.sqrt(np.partition(d2[:, rows], k - 1, axis=1)[:, :k]).mean(axis=1)
        return out

    def squared_distances(self, Z: FloatArray, complete: bool | None = None) -> FloatArray:
        """Squared distances (n_queries, n_samples) over the features both sides have,
        scaled to the full feature count (as scikit-learn's ``nan_euclidean``);
        ``complete``: neither side misses a feature (None: found out)."""
        if complete is None:
            complete = self._complete and not np.isnan(Z).any()
        if complete:  # the usual case: one product
            sq = (Z**2).sum(axis=1)[:, None] + self._sq_norms - 2.0 * Z @ self._filled.T
            return np.maximum(sq, 0.0)
        zq = np.nan_to_num(Z)
        mq = (~np.isnan(Z)).astype(np.float64)
        sq = (zq**2) @ self._present.T + mq @ self._filled_sq.T - 2.0 * zq @ self._filled.T
        both = mq @ self._present.T
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(both > 0, np.maximum(sq, 0.0) * (Z.shape[1] / both), np.inf)
