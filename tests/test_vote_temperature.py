"""Temperature scaling of the learner's votes: the label never changes, over-confidence is undone."""

from __future__ import annotations

import numpy as np
import pytest

from ffc_cad.evaluation.calibration import expected_calibration_error, fit_temperature
from ffc_cad.learning.classifier import FeatureClassifier
from ffc_cad.learning.learners import temper
from ffc_cad.params import Params, ParamsError


def _overconfident(n: int = 3000, accuracy: float = 0.75, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Votes that give the predicted class 0.98 while only ``accuracy`` of the predictions are right."""
    rng = np.random.default_rng(seed)
    pred = rng.integers(0, 3, n)
    right = rng.random(n) < accuracy
    true = np.where(right, pred, (pred + rng.integers(1, 3, n)) % 3)
    votes = np.full((n, 3), 0.01)
    votes[np.arange(n), pred] = 0.98
    return votes, true


def test_temper_keeps_each_rows_order_and_sums_to_one():
    rng = np.random.default_rng(1)
    p = rng.dirichlet(np.full(4, 0.3), size=200)
    p[0] = [1.0, 0.0, 0.0, 0.0]
    for t in (0.3, 1.0, 2.5, 50.0):
        q = temper(p, t)
        np.testing.assert_allclose(q.sum(axis=1), 1.0)
        assert (np.argmax(q, axis=1) == np.argmax(p, axis=1)).all()
        np.testing.assert_array_equal(np.argsort(q[1:], axis=1, kind="stable"), np.argsort(p[1:], axis=1, kind="stable"))
    assert temper(p, 1.0) is p
    assert temper(p, 2.5)[1:].max(axis=1).mean() < p[1:].max(axis=1).mean()  # T > 1 softens
    assert temper(p, 0.3)[1:].max(axis=1).mean() > p[1:].max(axis=1).mean()  # T < 1 sharpens
    np.testing.assert_allclose(temper(p[1:], 1e6), 0.25, atol=1e-4)  # towards uniform
    np.testing.assert_array_equal(temper(p[:1], 3.0), p[:1])  # a zero vote stays zero


def test_fit_temperature_undoes_over_and_under_confidence():
    votes, true = _overconfident()
    t = fit_temperature(votes, true)
    assert t > 1.5
    conf = lambda v: v.max(axis=1)  # noqa: E731
    right = np.argmax(votes, axis=1) == true
    before = expected_calibration_error(conf(votes), right)
    after = expected_calibration_error(conf(temper(votes, t)), right)
    assert before > 0.2 and after < 0.03
    # votes that are right 99 % of the time at 0.6 confidence are under-confident: T < 1
    soft = np.full((len(votes), 3), 0.2)
    soft[np.arange(len(votes)), true] = 0.6
    soft[:30] = soft[:30, [1, 2, 0]]
    assert fit_temperature(soft, true) < 1.0
    assert fit_temperature(np.zeros((0, 3)), np.zeros(0, int)) == 1.0
    with pytest.raises(ValueError):
        fit_temperature(votes, true[:-1])


def test_the_classifier_reports_tempered_votes_with_the_same_labels():
    rng = np.random.default_rng(2)
    x = np.r_[rng.normal(0, 1, (60, 5)), rng.normal(1.5, 1, (60, 5)), rng.normal(-1.5, 1, (60, 5))]
    y = ["boss"] * 60 + ["rib"] * 60 + ["other"] * 60
    xt = rng.normal(0, 1.5, (40, 5))
    gb = {"classifier": "gradient-boosting", "n_estimators": 30}
    plain = FeatureClassifier(Params(**gb, vote_temperature=1.0)).fit_vectors(x, y)
    warm = FeatureClassifier(Params(**gb, vote_temperature=3.0)).fit_vectors(x, y)
    assert (plain.predict_vectors(xt) == warm.predict_vectors(xt)).all()
    vp, vw = plain.votes_vectors(xt), warm.votes_vectors(xt)
    np.testing.assert_allclose(vw, temper(vp, 3.0))
    assert vw.max(axis=1).mean() < vp.max(axis=1).mean()
    # the k-NN vote is a neighbour count: untouched by the temperature
    k1 = FeatureClassifier(Params(classifier="knn", k_neighbors=5)).fit_vectors(x, y)
    k3 = FeatureClassifier(Params(classifier="knn", k_neighbors=5, vote_temperature=3.0)).fit_vectors(x, y)
    np.testing.assert_array_equal(k1.votes_vectors(xt), k3.votes_vectors(xt))
    with pytest.raises(ParamsError, match="vote_temperature"):
        Params(vote_temperature=0.0)


def test_a_model_file_without_a_temperature_takes_the_default(tmp_path):
    """The bundled model was written before ``vote_temperature`` existed: it loads with the default."""
    import json
    import zipfile

    from ffc_cad.api import load_model, model_params
    from ffc_cad.learning.modelio import save_model

    bundled = load_model()
    assert model_params(bundled).vote_temperature == Params().vote_temperature
    path = tmp_path / "m.npz"
    save_model(bundled, path)
    with zipfile.ZipFile(path) as z:
        assert json.loads(z.read("model.json"))["params"]["vote_temperature"] == Params().vote_temperature
