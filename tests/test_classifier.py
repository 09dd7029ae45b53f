"""Feature classifier: learning separable data, votes, deterministic ties, extensible classes."""

from __future__ import annotations

import numpy as np
import pytest

from ffc_cad.descriptors import FeatureDescriptor
from ffc_cad.learning.classifier import FeatureClassifier
from ffc_cad.params import Params


def _clf(**changes) -> FeatureClassifier:
    """The k-NN vote from Params (toy descriptors carry no shape or casting block: their weights 0)."""
    return FeatureClassifier(Params(**{"shape_weight": 0.0, "casting_weight": 0.0, "classifier": "knn", **changes}))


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
    clf = _clf(n_words=6, seed=0)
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
    clf = _clf(n_words=8).fit(train, y)
    assert list(clf.classes_) == sorted(names)
    assert set(clf.predict(train)) == set(names)


def test_vector_level_and_tie_break() -> None:
    X = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 3.0], [10.0, 10.0]])
    y = ["b", "a", "c", "a"]
    clf = _clf(k_neighbors=3).fit_vectors(X, y)
    q = np.array([[0.1, 0.0]])  # neighbours b (0.1), a (0.9), c (~3.0): a three-way tie of one vote each
    assert clf.votes_vectors(q).tolist() == [[1 / 3, 1 / 3, 1 / 3]]
    assert clf.predict_vectors(q).tolist() == ["b"]  # the tied class with the nearest member
    q2 = np.array([[0.9, 0.0]])  # a is nearest now
    assert clf.predict_vectors(q2).tolist() == ["a"]
    # equal distances: the earlier training vector counts as nearer -> deterministic
    clf2 = _clf(k_neighbors=2).fit_vectors(np.array([[1.0], [-1.0]]), ["y", "x"])
    assert [clf2.predict_vectors(np.array([[0.0]]))[0] for _ in range(3)] == ["y", "y", "y"]
    # majority beats nearness
    clf3 = _clf(k_neighbors=3).fit_vectors(np.array([[0.0], [1.0], [1.1]]), ["p", "q", "q"])
    assert clf3.predict_vectors(np.array([[0.0]]))[0] == "q"
    assert np.allclose(clf3.votes_vectors(np.array([[0.0]])), [[1 / 3, 2 / 3]])


def test_k_capped_and_weights() -> None:
    clf = _clf(k_neighbors=3).fit_vectors(np.array([[0.0], [5.0]]), ["a", "b"])
    assert clf.predict_vectors(np.array([[4.0]]))[0] == "b"
    train, y = _dataset(["boss", "rib"], per=3)
    th_only = _clf(n_words=4, bof_weight=0.0).fit(train, y)
    assert th_only.vectors_.shape[1] == 50  # a block of weight 0 is left out
    assert np.array_equal(th_only.vectors_, np.vstack([d.th for d in train]))


def test_deterministic_and_errors() -> None:
    train, y = _dataset(["boss", "rib"], per=4)
    a = _clf(n_words=5, seed=3).fit(train, y)
    b = _clf(n_words=5, seed=3).fit(train, y)
    assert np.array_equal(a.vectors_, b.vectors_)
    with pytest.raises(ValueError):
        _clf().fit(train, y[:-1])
    with pytest.raises(ValueError):
        _clf().fit_vectors(np.zeros((2, 3)), ["a", ""])
    with pytest.raises(ValueError):
        a.predict_vectors(np.zeros((1, 3)))


def test_decide_matches_predict_on_ties() -> None:
    X = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 3.0]])
    clf = _clf(k_neighbors=3).fit_vectors(X, ["z", "a", "m"])
    q = np.array([[0.1, 0.0], [0.9, 0.0], [0.0, 2.9]])
    votes = clf.votes_vectors(q)
    assert np.allclose(votes, 1 / 3)  # all three-way ties
    assert clf.decide(votes, q).tolist() == clf.predict_vectors(q).tolist() == ["z", "a", "m"]


def test_settings_come_from_params_and_clone() -> None:
    from sklearn.base import clone

    assert FeatureClassifier().params_ == Params()  # the same defaults, from one place
    p = Params(n_words=4, k_neighbors=1, shape_weight=0.0, casting_weight=0.0, classifier="knn")
    clf = FeatureClassifier(p)
    assert clf.get_params() == {"params": p}
    twin = clone(clf)
    assert twin.params == p and twin is not clf
    train, y = _dataset(["boss", "rib"], per=3)
    assert np.array_equal(twin.fit(train, y).vectors_, clf.fit(train, y).vectors_)
    clf.set_params(params=Params(n_words=3, shape_weight=0.0, casting_weight=0.0, classifier="knn"))
    assert clf.fit(train, y).bof_.codebook_.shape == (3, 375)


def test_from_arrays_checks_shapes() -> None:
    train, y = _dataset(["boss", "rib"], per=3)
    clf = _clf(n_words=4).fit(train, y)
    back = FeatureClassifier.from_arrays(clf.params_, clf.bof_.codebook_, clf.vectors_, clf.labels_, clf.classes_)
    assert np.array_equal(back.predict(train), clf.predict(train))
    with pytest.raises(ValueError, match="codebook"):
        FeatureClassifier.from_arrays(Params(n_words=5, shape_weight=0.0), clf.bof_.codebook_, clf.vectors_,
                                      clf.labels_, clf.classes_)
    with pytest.raises(ValueError, match="columns"):  # shape block expected by the params, absent in the vectors
        FeatureClassifier.from_arrays(Params(n_words=4), clf.bof_.codebook_, clf.vectors_, clf.labels_, clf.classes_)
