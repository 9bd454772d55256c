"""k-nearest-neighbour posture classifier on standardized features, tolerant of NaN features."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from sklearn.base import BaseEstimator, ClassifierMixin

FloatArray = npt.NDArray[np.float64]

#: Class labels, in the column order of `PostureKNN.predict_proba`.
SITTING = "sitting"
STANDING = "standing"
UNKNOWN = "unknown"
CLASSES: tuple[str, str] = (SITTING, STANDING)


class PostureKNN(ClassifierMixin, BaseEstimator):
    """Distance-weighted k-NN over standardized posture features.

    Distances use only the features present in both the query and the sample (scaled up to
    the full feature count, as scikit-learn's ``nan_euclidean`` does), so a pose with one leg
    hidden is still compared fairly. A query with fewer than ``min_features`` features, or
    without ``required_feature``, gets no prediction (NaN probability, label "unknown").

    Parameters
    ----------
    n_neighbors : int, default 9
        Neighbours voting for each query.
    weights : {"distance", "uniform"}, default "distance"
        Vote weight: inverse distance, or equal.
    min_features : int, default 3
        Fewest features a query needs to be classified.
    required_feature : int or None, default 2
        Column that must be present (thigh inclination, the most telling one); None for none.

    Attributes
    ----------
    classes_ : ndarray of shape (2,)
        ``["sitting", "standing"]``.
    mean_ : ndarray of shape (n_features,)
    scale_ : ndarray of shape (n_features,)
        Standardization of each feature, from the training samples (NaN ignored).
    samples_ : ndarray of shape (n_samples, n_features)
        Standardized training samples (NaN where a feature was missing).
    labels_ : ndarray of shape (n_samples,), int
        0 sitting, 1 standing.
    filled_, present_, filled_sq_, sq_norms_, complete_, class_index_
        Precomputed forms of ``samples_`` for fast distances (NaN as 0 and its mask, their
        squares, row norms, whether nothing is missing, the rows of each class).
    n_features_in_ : int
    """

    def __init__(
        self, *, n_neighbors: int = 9, weights: str = "distance", min_features: int = 3,
        required_feature: int | None = 2,
    ) -> None:
        self.n_neighbors = n_neighbors
        self.weights = weights
        self.min_features = min_features
        self.required_feature = required_feature

    def fit(self, X: npt.ArrayLike, y: npt.ArrayLike) -> PostureKNN:
        """Learn from samples.

        Parameters
        ----------
        X : array of shape (n_samples, n_features)
            Features (NaN allowed).
        y : array of shape (n_samples,)
            ``"sitting"`` or ``"standing"``.

        Returns
        -------
        self : PostureKNN
        """
        X = np.asarray(X, dtype=np.float64)
        y = np.asarray(y).astype(str)
        if X.ndim != 2 or y.shape != (X.shape[0],):
            raise ValueError(f"X must be (n_samples, n_features) and y (n_samples,), got "
                             f"{X.shape} and {y.shape}")
        bad = sorted(set(y) - set(CLASSES))
        if bad:
            raise ValueError(f"labels must be sitting or standing, got {', '.join(bad)}")
        if not set(CLASSES) <= set(y):
            raise ValueError("training samples need both sitting and standing")
        if self.weights not in ("distance", "uniform"):
            raise ValueError(f"weights must be 'distance' or 'uniform', got {self.weights!r}")
        self.classes_ = np.array(CLASSES)
        self.n_features_in_ = X.shape[1]
        self.mean_ = np.nanmean(X, axis=0)
        scale = np.nanstd(X, axis=0)
        self.scale_ = np.where(scale > 0, scale, 1.0)
        self.samples_ = (X - self.mean_) / self.scale_
        self.labels_ = (y == STANDING).astype(np.int64)
        self.filled_ = np.nan_to_num(self.samples_)
        self.present_ = (~np.isnan(self.samples_)).astype(np.float64)
        self.filled_sq_ = self.filled_**2
        self.complete_ = bool(self.present_.all())
        self.sq_norms_ = self.filled_sq_.sum(axis=1)
        self.class_index_ = [np.flatnonzero(self.labels_ == c) for c in (0, 1)]
        return self

    def _usable(self, X: FloatArray) -> npt.NDArray[np.bool_]:
        present = ~np.isnan(X)
        ok = present.sum(axis=1) >= self.min_features
        if self.required_feature is not None:
            ok &= present[:, self.required_feature]
        return ok

    def assess(self, X: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Standing probability and per-class typicality distances.

        Parameters
        ----------
        X : array of shape (n_queries, n_features)

        Returns
        -------
        p_standing : ndarray of shape (n_queries,)
            Weighted share of standing among the ``n_neighbors`` nearest samples, in [0, 1];
            NaN where the query has too few features.
        class_distance : ndarray of shape (n_queries, 2)
            Mean standardized distance to the ``n_neighbors`` nearest sitting (column 0) and
            standing (column 1) samples; NaN where the query has too few features.
        """
        X = np.atleast_2d(np.asarray(X, dtype=np.float64))
        if X.shape[1] != self.n_features_in_:
            raise ValueError(f"X must have {self.n_features_in_} features, got {X.shape[1]}")
        p = np.full(X.shape[0], np.nan)
        dist = np.full((X.shape[0], 2), np.nan)
        ok = self._usable(X)
        if ok.any():
            d2 = self._squared_distances((X[ok] - self.mean_) / self.scale_)
            p[ok] = self._vote(d2)
            dist[ok] = np.stack([self._class_distance(d2[:, idx])
                                 for idx in self.class_index_], axis=1)
        return p, dist

    def standing_probability(self, X: npt.ArrayLike) -> FloatArray:
        """Weighted share of standing neighbours, shape (n_queries,); see `assess`."""
        return self.assess(X)[0]

    def _squared_distances(self, Z: FloatArray) -> FloatArray:
        """Squared distances (n_queries, n_samples) over the features both sides have,
        scaled to the full feature count (as scikit-learn's ``nan_euclidean``)."""
        if self.complete_ and not np.isnan(Z).any():  # the usual case: one product
            sq = (Z**2).sum(axis=1)[:, None] + self.sq_norms_ - 2.0 * Z @ self.filled_.T
            return np.maximum(sq, 0.0)
        zq = np.nan_to_num(Z)
        mq = (~np.isnan(Z)).astype(np.float64)
        sq = (zq**2) @ self.present_.T + mq @ self.filled_sq_.T - 2.0 * zq @ self.filled_.T
        both = mq @ self.present_.T
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(both > 0, np.maximum(sq, 0.0) * (Z.shape[1] / both), np.inf)

    def _class_distance(self, d2: FloatArray) -> FloatArray:
        k = min(self.n_neighbors, d2.shape[1])
        return np.sqrt(np.partition(d2, k - 1, axis=1)[:, :k]).mean(axis=1)

    def _vote(self, d2: FloatArray) -> FloatArray:
        k = min(self.n_neighbors, d2.shape[1])
        idx = np.argpartition(d2, k - 1, axis=1)[:, :k]
        d = np.sqrt(np.take_along_axis(d2, idx, axis=1))
        w = 1.0 / (d + 1e-6) if self.weights == "distance" else np.ones_like(d)
        w = np.where(np.isfinite(d), w, 0.0)
        total = w.sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(total > 0, (w * self.labels_[idx]).sum(axis=1) / total, np.nan)

    def predict_proba(self, X: npt.ArrayLike) -> FloatArray:
        """Probabilities of shape (n_queries, 2), columns as `classes_` (NaN rows: unknown)."""
        p = self.standing_probability(X)
        return np.stack([1.0 - p, p], axis=1)

    def predict(self, X: npt.ArrayLike) -> npt.NDArray[np.str_]:
        """Labels of shape (n_queries,): ``sitting``, ``standing`` or ``unknown``."""
        p = self.standing_probability(X)
        out = np.where(p >= 0.5, STANDING, SITTING).astype("<U8")
        out[np.isnan(p)] = UNKNOWN
        return out
