"""FeatureClassifier with a learner other than the k-NN vote: sklearn contract, votes, neighbours, model files."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
from sklearn.base import clone

from ffc_cad.descriptors import FeatureDescriptor
from ffc_cad.learning import FeatureClassifier, learners, load_model, save_model
from ffc_cad.learning.recipe import with_recipe
from ffc_cad.params import LEARNERS, Params, ParamsError


def _descriptor(rng: np.random.Generator, kind: int) -> FeatureDescriptor:
    k = int(rng.integers(30, 60))
    pfh = rng.random((k, 375)) * 0.1
    pfh[:, 100 * kind:100 * kind + 20] += rng.random((k, 20))
    pfh /= pfh.sum(axis=1, keepdims=True)
    th = np.exp(-0.5 * ((np.arange(50) - (10 + 12 * kind)) / 2.0) ** 2) + rng.random(50) * 0.01
    shape = 0.02 * rng.random(12)
    casting = np.clip(0.3 * kind + 0.05 * rng.random(10), 0, 1)
    return FeatureDescriptor(np.arange(k), np.zeros((k, 3)), pfh, th / th.sum(), {}, shape=shape, casting=casting)


def _dataset(per: int, seed: int):
    rng = np.random.default_rng(seed)
    names = ["boss", "other", "rib"]
    descs = [_descriptor(rng, k) for k in range(3) for _ in range(per)]
    return descs, [names[k] for k in range(3) for _ in range(per)]


def _params(learner: str) -> Params:
    return Params(n_words=6, classifier=learner, casting_weight=1.0, n_estimators=40, k_neighbors=3)


@pytest.mark.parametrize("learner", LEARNERS)
def test_each_learner_learns_and_votes(learner: str) -> None:
    train, y = _dataset(25, 0)  # boosting's leaves need 20 samples (scikit-learn's default)
    test, y_test = _dataset(4, 1)
    clf = FeatureClassifier(_params(learner)).fit(train, y)
    assert clf.vectors_.shape == (75, 6 + 50 + 12 + 10)  # the casting block is in the vector
    assert (clf.learner_ is None) == (learner == "knn")
    assert clf.score(test, y_test) == 1.0
    votes = clf.votes(test)
    assert votes.shape == (12, 3) and np.allclose(votes.sum(axis=1), 1.0)
    vec = clf.transform(test)
    # the label is the most voted class, and the nearest training features are still the k-NN's
    assert np.array_equal(clf.classes_[votes.argmax(axis=1)], clf.predict(test))
    nb = clf.neighbours(vec)
    assert nb.shape == (12, 3)
    assert np.all(clf.labels_[nb[:, 0]] == np.searchsorted(clf.classes_, y_test))


@pytest.mark.parametrize("learner", ["random-forest", "svm", "gradient-boosting"])
def test_model_file_refits_the_same_learner(tmp_path: Path, learner: str) -> None:
    train, y = _dataset(6, 2)
    test, _ = _dataset(5, 3)
    clf = FeatureClassifier(_params(learner)).fit(train, y)
    path = tmp_path / "m.npz"
    save_model(clf, path)
    with zipfile.ZipFile(path) as zf:
        assert sorted(zf.namelist()) == ["codebook.npy", "labels.npy", "model.json", "vectors.npy"]  # no estimator
        meta = json.loads(zf.read("model.json"))
    assert meta["schema_version"] == 3 and meta["params"]["classifier"] == learner
    learners._FITTED.clear()  # no fit to reuse: the load fits again
    back = load_model(path)
    assert back.learner_ is not clf.learner_
    assert np.array_equal(back.votes(test), clf.votes(test))  # refitted with the fixed random state
    assert load_model(path).learner_ is back.learner_  # the same model again in this process: the fit is reused
    assert np.array_equal(back.predict(test), clf.predict(test))
    assert back.get_params() == clf.get_params()
    fresh = clone(clf)
    assert fresh.get_params()["params"] == clf.params_ and not hasattr(fresh, "learner_")


def test_schema_2_file_reads_as_the_knn_without_casting(tmp_path: Path) -> None:
    train, y = _dataset(5, 4)
    test, _ = _dataset(3, 5)
    clf = FeatureClassifier(Params(n_words=6, k_neighbors=3, classifier="knn", casting_weight=0.0)).fit(train, y)
    path = tmp_path / "m.npz"
    save_model(clf, path)
    with zipfile.ZipFile(path) as zf:
        members = {n: zf.read(n) for n in zf.namelist()}
    meta = json.loads(members["model.json"])
    meta["schema_version"] = 2
    for added in ("casting_weight", "classifier", "n_estimators", "max_features", "svm_c", "learning_rate",
                  "casting_wall_deg"):
        del meta["params"][added]
    members["model.json"] = json.dumps(meta).encode()
    old = tmp_path / "old.npz"
    with zipfile.ZipFile(old, "w") as zf:
        for n, data in members.items():
            zf.writestr(n, data)
    back = load_model(old)
    assert back.params_.classifier == "knn" and back.params_.casting_weight == 0.0
    assert np.array_equal(back.predict(test), clf.predict(test))


def test_recipe_switches_learner_without_retraining() -> None:
    train, y = _dataset(6, 6)
    test, _ = _dataset(3, 7)
    rf = FeatureClassifier(_params("random-forest")).fit(train, y)
    knn_params = Params(n_words=6, classifier="knn", casting_weight=0.0, n_estimators=40, k_neighbors=3)
    as_knn = with_recipe(rf, knn_params)
    direct = FeatureClassifier(knn_params).fit(train, y)
    assert as_knn.learner_ is None
    assert np.array_equal(as_knn.predict(test), direct.predict(test))
    assert np.array_equal(as_knn.votes(test), direct.votes(test))


def test_bad_learner_settings_are_refused() -> None:
    with pytest.raises(ParamsError, match="classifier"):
        Params(classifier="perceptron")
    with pytest.raises(ParamsError, match="max_features"):
        Params(max_features=1.5)
    with pytest.raises(ParamsError, match="svm_c"):
        Params(svm_c=0.0)


def test_train_and_evaluate_options_set_the_learner_and_the_casting_weight() -> None:
    from ffc_cad.cli import build_parser

    args = build_parser().parse_args(["train", "data", "--out", "m.npz", "--classifier", "svm", "--casting-weight", "0.5"])
    from ffc_cad.cli import _params_from_args

    p = _params_from_args(Params(), args)
    assert (p.classifier, p.casting_weight) == ("svm", 0.5)
    with pytest.raises(SystemExit):
        build_parser().parse_args(["evaluate", "data", "--classifier", "perceptron"])
