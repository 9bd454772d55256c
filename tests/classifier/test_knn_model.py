"""The k-NN estimator, model files and sample tables."""

from __future__ import annotations

import json

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.exceptions import NotFittedError
from sklearn.utils.estimator_checks import parametrize_with_checks

from classifier.evidence import posture_evidence
from classifier.features import FEATURE_NAMES, posture_features
from classifier.knn import PostureKNN
from classifier.model import (
    MODEL_VERSION,
    SampleTable,
    default_model,
    default_samples,
    edit_samples,
    load_model,
    parse_samples,
    read_samples,
    save_model,
    train,
    write_samples,
)
from iaso.errors import InputFileError
from tests.classifier import skeletons as sk


def _clusters(n=40, seed=0):
    rng = np.random.default_rng(seed)
    sit = rng.normal([90, 90, 85, 10, 10, 0.5], [5, 5, 5, 3, 3, 0.03], (n, 6))
    stand = rng.normal([10, 10, 8, 8, 8, 0.95], [5, 5, 5, 3, 3, 0.03], (n, 6))
    return np.vstack([sit, stand]), np.array(["sitting"] * n + ["standing"] * n)


def test_estimator_conventions():
    X, y = _clusters()
    est = PostureKNN(n_neighbors=5)
    assert est.get_params() == {"n_neighbors": 5, "weights": "distance"}
    assert est.fit(X, y) is est
    assert list(est.classes_) == ["sitting", "standing"]
    assert est.n_features_in_ == 6
    assert not hasattr(clone(est), "samples_")
    with pytest.raises(TypeError):
        PostureKNN(5)  # keyword-only


def test_predictions_probabilities_and_nan_features():
    X, y = _clusters()
    est = PostureKNN().fit(X, y)
    q = np.array([[88, 92, 80, 12, 9, 0.52], [12, 8, 5, 9, 7, 0.94]])
    assert list(est.predict(q)) == ["sitting", "standing"]
    np.testing.assert_allclose(est.predict_proba(q).sum(axis=1), 1.0)
    assert est.score(X, y) == 1.0
    partial = q.copy()
    partial[:, [0, 3, 5]] = np.nan  # no ankle: knee, shank, pelvis height unknown
    assert list(est.predict(partial)) == ["sitting", "standing"]
    nothing = np.full((1, 6), np.nan)  # no feature in common: the classes' shares
    np.testing.assert_allclose(est.predict_proba(nothing), [[0.5, 0.5]])
    dist = est.class_distance(q)
    assert dist[0, 0] < dist[0, 1] and dist[1, 1] < dist[1, 0]


def test_the_temporal_layer_abstains_on_poses_showing_too_little():
    X, y = _clusters()
    est = PostureKNN().fit(X, y)
    q = np.array([[88, 92, 80, 12, 9, 0.52], [12, 8, 5, 9, 7, 0.94]])
    too_little = np.full((1, 6), np.nan)
    too_little[0, 2] = 80  # the thigh alone
    no_thigh = q[:1].copy()
    no_thigh[0, 2] = np.nan
    p, dist = posture_evidence(est, np.vstack([q, too_little, no_thigh]))
    np.testing.assert_allclose(p[:2], est.predict_proba(q)[:, 1])
    np.testing.assert_allclose(dist[:2], est.class_distance(q))
    assert np.isnan(p[2:]).all() and np.isnan(dist[2:]).all()
    with pytest.raises(ValueError, match="classes sitting and standing, got a, b"):
        posture_evidence(PostureKNN().fit(X, np.where(y == "sitting", "a", "b")), q)


def _queries(n, seed=1):
    """``n`` poses between the clusters, a quarter of them missing features."""
    rng = np.random.default_rng(seed)
    q = rng.uniform([0, 0, 0, 0, 0, 0.4], [100, 100, 95, 20, 20, 1.0], (n, 6))
    q[rng.random((n, 6)) < 0.05] = np.nan
    return q


@pytest.mark.parametrize("with_nan", [False, True])
def test_many_queries_are_scored_in_chunks_as_in_one_pass(monkeypatch, with_nan):
    """A recording longer than `QUERY_CHUNK` frames gets, bit for bit, the answers all its
    queries at once gave (their (queries, samples) distances held together, 0.1 MB a
    frame): the same arithmetic per query, complete or not; and the class distances are
    scikit-learn's ``nan_euclidean`` ones."""
    from sklearn.metrics.pairwise import nan_euclidean_distances

    from classifier import neighbours

    model = default_model()
    X = _queries(3 * neighbours.QUERY_CHUNK + 17)
    if not with_nan:
        X = np.nan_to_num(X, nan=50.0)
    chunked = model.assess(X)
    live = model._nb  # the live takes' and iaso process's form, without scikit-learn
    chunked_live = live.assess(X)
    monkeypatch.setattr(neighbours, "QUERY_CHUNK", 10**9)
    whole = model.assess(X)
    for got, want in zip(chunked_live, whole, strict=True):
        np.testing.assert_array_equal(got, want)
    for got, want in zip(chunked, whole, strict=True):
        np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(model.predict_proba(X), whole[0])
    np.testing.assert_array_equal(model.class_distance(X), whole[1])
    d = nan_euclidean_distances((X - model.mean_) / model.scale_, model.samples_)
    k = model.n_neighbors
    for c, rows in enumerate(live._class_rows):
        ref = np.sort(d[:, rows], axis=1)[:, :k].mean(axis=1)
        np.testing.assert_allclose(chunked[1][:, c], ref, rtol=1e-6, atol=1e-9)


@parametrize_with_checks([PostureKNN(), PostureKNN(n_neighbors=3, weights="uniform")])
def test_scikit_learn_estimator_checks(estimator, check):
    """All of ``check_estimator``'s checks (54 in scikit-learn 1.9); the array-API one skips
    itself unless SCIPY_ARRAY_API is set (the estimator is numpy-only)."""
    check(estimator)


def test_predicting_before_fitting_says_so():
    with pytest.raises(NotFittedError):
        PostureKNN().predict(np.zeros((1, 6)))


def test_fit_errors():
    X, y = _clusters()
    with pytest.raises(ValueError, match="n_neighbors must be a positive integer"):
        PostureKNN(n_neighbors=0).fit(X, y)
    with pytest.raises(ValueError, match="weights"):
        PostureKNN(weights="gaussian").fit(X, y)
    with pytest.raises(ValueError, match="6 features"):
        PostureKNN().fit(X, y).predict(X[:, :4])


def test_default_model_on_synthetic_skeletons():
    model = default_model()
    poses = np.stack([sk.standing(), sk.sitting(), sk.pose(5, 0, 10), sk.pose(95, 0, 0)])
    assert list(model.predict(posture_features(poses, "+z"))) == [
        "standing", "sitting", "standing", "sitting"]


def test_default_samples_come_from_real_recordings():
    s = default_samples()
    recs = set(s.recording)
    assert "office" in recs and sum(r.startswith("kinect_") for r in recs) == 35
    assert set(s.labels) == {"sitting", "standing"}
    assert s.features.shape == (len(s), len(FEATURE_NAMES))


def test_editing_drops_rows_other_recordings_contradict():
    X, y = _clusters()
    rec = np.array(["a", "b"] * (len(y) // 2))
    glitch = np.array([[90, 90, 85, 10, 10, 0.5]])  # a sitting pose labelled standing
    table = SampleTable(np.append(rec, "c"), np.arange(len(y) + 1),
                        np.append(y, "standing"), np.vstack([X, glitch]))
    edited = edit_samples(table)
    assert len(edited) == len(y) and "c" not in set(edited.recording)


def test_model_roundtrip(tmp_path):
    X, y = _clusters()
    X[3, 1] = np.nan
    model = PostureKNN(n_neighbors=7).fit(X, y)
    path = tmp_path / "m.json"
    save_model(path, model)
    again = load_model(path)
    assert again.get_params() == model.get_params()
    q = _clusters(seed=5)[0]
    np.testing.assert_allclose(again.predict_proba(q), model.predict_proba(q))


def test_version_1_model_files_still_load(tmp_path):
    """Version 1 stored the abstention rule as parameters; it is the temporal layer's now."""
    X, y = _clusters()
    model = PostureKNN().fit(X, y)
    path = tmp_path / "m.json"
    save_model(path, model)
    doc = json.loads(path.read_text())
    doc["version"] = 1
    doc["params"].update(min_features=3, required_feature=2)
    path.write_text(json.dumps(doc))
    np.testing.assert_allclose(load_model(path).predict_proba(X), model.predict_proba(X))
    doc["params"]["min_features"] = 5
    path.write_text(json.dumps(doc))
    with pytest.raises(InputFileError, match="version 1 model with min_features other than 3"):
        load_model(path)


def test_model_file_errors(tmp_path):
    X, y = _clusters()
    path = tmp_path / "m.json"
    save_model(path, PostureKNN().fit(X, y))
    doc = json.loads(path.read_text())
    doc["version"] = MODEL_VERSION + 1
    other = tmp_path / "other.json"
    other.write_text(json.dumps(doc))
    with pytest.raises(InputFileError, match=r"other.json: posture model version 3, this iaso "
                                             r"reads version 2"):
        load_model(other)
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "iaso-posture-mo')
    with pytest.raises(InputFileError, match=r"bad.json: not a posture model"):
        load_model(bad)
    bad.write_bytes(b"\x80\x04\x95 pickle")
    with pytest.raises(InputFileError, match="not a posture model"):
        load_model(bad)
    doc["version"] = MODEL_VERSION
    doc["samples"] = doc["samples"][:-3]
    bad.write_text(json.dumps(doc))
    with pytest.raises(InputFileError, match="malformed posture model"):
        load_model(bad)
    with pytest.raises(InputFileError, match=r"nope.json"):
        load_model(tmp_path / "nope.json")


def test_sample_table_io(tmp_path):
    X, y = _clusters(5)
    X[0, 0] = np.nan
    t = SampleTable(np.array(["r"] * len(y)), np.arange(len(y)), y, X)
    path = tmp_path / "s.csv"
    write_samples(path, t)
    back = read_samples(path)
    np.testing.assert_allclose(back.features, X, rtol=1e-3)
    assert list(back.labels) == list(y)
    assert len(train(back).labels_) == len(y)


def test_sample_table_errors():
    with pytest.raises(InputFileError, match=r"x.csv: missing column"):
        parse_samples("label,knee_flexion_deg\nsitting,3\n", "x.csv")
    head = "label," + ",".join(FEATURE_NAMES) + "\n"
    with pytest.raises(InputFileError, match=r"x.csv: column label must be sitting or standing"):
        parse_samples(head + "lying,1,2,3,4,5,6\n", "x.csv")
    with pytest.raises(InputFileError, match="row 2, column hip_flexion_deg: expected a number"):
        parse_samples(head + "sitting,1,x,3,4,5,6\n", "x.csv")
    with pytest.raises(InputFileError, match="both sitting and standing"):
        train(parse_samples(head + "sitting,1,2,3,4,5,6\n", "x.csv"))


def test_the_live_default_model_answers_as_the_estimator_to_the_last_bit():
    """A live take labels with `Neighbours` (no scikit-learn); the estimator delegates to
    the same arithmetic, so both give identical probabilities and distances."""
    from classifier.model import default_model, default_neighbours, default_samples

    est, nb = default_model(), default_neighbours()
    X = default_samples().features
    X = np.vstack([X, np.where(np.arange(X.shape[1]) % 2, np.nan, X[:50])])  # NaN features
    p_est, d_est = est.assess(X)
    p_nb, d_nb = nb.assess(X)
    np.testing.assert_array_equal(p_est, p_nb)
    np.testing.assert_array_equal(d_est, d_nb)
    assert list(nb.classes_) == list(est.classes_) and nb.samples_.shape == est.samples_.shape
