"""Feature classifier: learning separable data, votes, deterministic ties, extensible classes."""

from __future__ import annotations

import numpy as np
import pytest

from ffc_cad.descriptors import FeatureDescriptor
from ffc_cad.learning.classifier import FeatureClassifier


def _descriptor(rng: np.random.Generator, kind: int, n_th: int = 50) -> FeatureDescriptor:
    """A toy descriptor: PFH rows peaked in a class-specific bin range, TH peaked at a class bin."""
    k = int(rng.integers(30, 60))
    pfh = rng.random((k, 375)) * 0.1
    pfh[:, 100 * kind:100 * kind + 20] += rng.random((k, 20))
    pfh /= pfh.sum(axis=1, keepdims=True)
    th = np.exp(-0.5 * ((np.arange(n_th) - (10 + 12 * kind)) / 2.0) ** 2) + rng.random(n_th) * 0.01
    return FeatureDescriptor(np.arange(k), np.zeros((k, 3)), pfh, th / th.sum(), {})


def _dataset(names: list[str], per: int = 6, seed: int = 0):
    rng = np.random.default_rng(seed)
    descs, labels = [], []
    for kind, name in enumerate(names):
        for _ in range(per):
            descs.append(_descriptor(rng, kind))
            labels.append(name)
    return descs, labels


def test_learns_separable_data() -> None:
    names = ["boss", "other", "rib"]
    train, y = _dataset(names, seed=0)
    test, y_test = _dataset(names, per=3, seed=1)
    clf = FeatureClassifier(n_words=6, random_state=0)
    assert clf.fit(train, y) is clf
    assert list(clf.classes_) == ["boss", "other", "rib"]
    assert clf.vectors_.shape == (18, 6 + 50)
    assert np.array_equal(clf.predict(test), np.asarray(y_test))
    assert clf.score(test, y_test) == 1.0
    v = clf.votes(test)
    assert v.shape == (9, 3) and np.allclose(v.sum(axis=1), 1.0)
    assert clf.transform(test).shape == (9, 56)


def test_new_class_names_work() -> None:
    names = ["flange", "boss", "web-thin", "rib"]
    train, y = _dataset(names, per=4)
    clf = FeatureClassifier(n_words=8).fit(train, y)
    assert list(clf.classes_) == sorted(names)
    assert set(clf.predict(train)) == set(names)


def test_vector_level_and_tie_break() -> None:
    X = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 3.0], [10.0, 10.0]])
    y = ["b", "a", "c", "a"]
    clf = FeatureClassifier(k_neighbors=3).fit_vectors(X, y)
    q = np.array([[0.1, 0.0]])  # neighbours b (0.1), a (0.9), c (~3.0): a three-way tie of one vote each
    assert clf.votes_vectors(q).tolist() == [[1 / 3, 1 / 3, 1 / 3]]
    assert clf.predict_vectors(q).tolist() == ["b"]  # the tied class with the nearest member
    q2 = np.array([[0.9, 0.0]])  # a is nearest now
    assert clf.predict_vectors(q2).tolist() == ["a"]
    # equal distances: the earlier training vector counts as nearer -> deterministic
    clf2 = FeatureClassifier(k_neighbors=2).fit_vectors(np.array([[1.0], [-1.0]]), ["y", "x"])
    assert [clf2.predict_vectors(np.array([[0.0]]))[0] for _ in range(3)] == ["y", "y", "y"]
    # majority beats nearness
    clf3 = FeatureClassifier(k_neighbors=3).fit_vectors(np.array([[0.0], [1.0], [1.1]]), ["p", "q", "q"])
    assert clf3.predict_vectors(np.array([[0.0]]))[0] == "q"
    assert np.allclose(clf3.votes_vectors(np.array([[0.0]])), [[1 / 3, 2 / 3]])


def test_k_capped_and_weights() -> None:
    clf = FeatureClassifier(k_neighbors=3).fit_vectors(np.array([[0.0], [5.0]]), ["a", "b"])
    assert clf.predict_vectors(np.array([[4.0]]))[0] == "b"
    train, y = _dataset(["boss", "rib"], per=3)
    th_only = FeatureClassifier(n_words=4, bof_weight=0.0).fit(train, y)
    assert np.allclose(th_only.vectors_[:, :4], 0.0)


def test_deterministic_and_errors() -> None:
    train, y = _dataset(["boss", "rib"], per=4)
    a = FeatureClassifier(n_words=5, random_state=3).fit(train, y)
    b = FeatureClassifier(n_words=5, random_state=3).fit(train, y)
    assert np.array_equal(a.vectors_, b.vectors_)
    with pytest.raises(ValueError):
        FeatureClassifier().fit(train, y[:-1])
    with pytest.raises(ValueError):
        FeatureClassifier().fit_vectors(np.zeros((2, 3)), ["a", ""])
    with pytest.raises(ValueError):
        a.predict_vectors(np.zeros((1, 3)))


def test_decide_matches_predict_on_ties() -> None:
    X = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 3.0]])
    clf = FeatureClassifier(k_neighbors=3).fit_vectors(X, ["z", "a", "m"])
    q = np.array([[0.1, 0.0], [0.9, 0.0], [0.0, 2.9]])
    votes = clf.votes_vectors(q)
    assert np.allclose(votes, 1 / 3)  # all three-way ties
    assert clf.decide(votes, q).tolist() == clf.predict_vectors(q).tolist() == ["z", "a", "m"]
