"""Another recipe (K_N, block weights) applied to a trained model equals training with that recipe."""

from __future__ import annotations

import numpy as np
import pytest

from ffc_cad.descriptors import FeatureDescriptor
from ffc_cad.errors import InputError
from ffc_cad.evaluation.recipes import PAPER_RECIPE, evaluation_params, paper_params
from ffc_cad.learning.classifier import FeatureClassifier
from ffc_cad.learning.recipe import with_recipe
from ffc_cad.params import Params, ParamsError


def _data(seed: int, per: int = 5):
    rng = np.random.default_rng(seed)
    descs, labels = [], []
    for kind, name in enumerate(("boss", "other", "rib")):
        for _ in range(per):
            k = int(rng.integers(20, 40))
            pfh = rng.random((k, 375)) * 0.1
            pfh[:, 100 * kind:100 * kind + 20] += rng.random((k, 20))
            th = rng.dirichlet(np.roll(np.linspace(5, 1, 50), 7 * kind))
            shape = np.concatenate([rng.dirichlet(np.ones(9)), rng.random(3)])
            descs.append(FeatureDescriptor(np.arange(k), np.zeros((k, 3)), pfh / pfh.sum(1, keepdims=True), th, {},
                                           shape=shape, casting=rng.random(10)))
            labels.append(name)
    return descs, labels


def test_paper_recipe_of_a_trained_model_equals_training_it() -> None:
    train, y = _data(0)
    test, _ = _data(1)
    shipped = FeatureClassifier(Params(th_weight=0.5, shape_weight=2.0)).fit(train, y)
    paper = paper_params(shipped.params_)
    assert (paper.k_neighbors, paper.shape_weight, paper.th_weight) == (3, 0.0, 1.0)
    assert (paper.classifier, paper.casting_weight) == ("knn", 0.0)
    derived = with_recipe(shipped, paper)
    trained = FeatureClassifier(paper).fit(train, y)
    np.testing.assert_allclose(derived.vectors_, trained.vectors_)
    assert derived.predict(test).tolist() == trained.predict(test).tolist()
    assert np.array_equal(derived.votes(test), trained.votes(test))


def test_recipe_refuses_what_needs_retraining() -> None:
    train, y = _data(0, per=3)
    paper = FeatureClassifier(paper_params(Params())).fit(train, y)
    with pytest.raises(ValueError, match="no shape block"):
        with_recipe(paper, Params.from_dict({**paper.params_.to_dict(), "shape_weight": 1.0}))
    with pytest.raises(ValueError, match="no casting block"):
        with_recipe(paper, Params.from_dict({**paper.params_.to_dict(), "casting_weight": 1.0}))
    with pytest.raises(ValueError, match="n_words"):
        with_recipe(paper, Params.from_dict({**paper.params_.to_dict(), "n_words": 4}))


def test_evaluation_params() -> None:
    base = Params()
    assert evaluation_params(base, {}, paper=False) == base
    p = evaluation_params(base, {"n_words": 6}, paper=True)
    assert p.k_neighbors == 3 and p.n_words == 6 and p.shape_weight == PAPER_RECIPE["shape_weight"]
    with pytest.raises(InputError, match="--paper"):
        evaluation_params(base, {"k_neighbors": 5}, paper=True)
    with pytest.raises(ParamsError, match="k_neighbors"):
        evaluation_params(base, {"k_neighbors": 0}, paper=False)
