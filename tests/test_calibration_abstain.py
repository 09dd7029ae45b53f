"""Calibration measures (ECE, reliability bins, abstain rate) and the report's ``uncertain`` flag."""

from __future__ import annotations

import dataclasses

from pathlib import Path

import numpy as np
import pytest

from ffc_cad import api
from ffc_cad.evaluation.calibration import abstain_summary, expected_calibration_error, plot_reliability, reliability
from ffc_cad.featuremap import load_feature_map

SAMPLE = Path(__file__).resolve().parents[1] / "samples" / "bracket.features.json"


def test_perfectly_calibrated_confidences_have_small_ece() -> None:
    rng = np.random.default_rng(0)
    conf = rng.choice([0.4, 0.6, 0.8, 1.0], size=20000)
    correct = rng.random(conf.size) < conf  # right exactly as often as the confidence says
    assert expected_calibration_error(conf, correct) < 0.02
    bins = reliability(conf, correct)
    assert [round(b.mean_confidence, 6) for b in bins] == [0.4, 0.6, 0.8, 1.0]
    assert sum(b.count for b in bins) == conf.size


def test_overconfident_classifier_has_the_gap_as_ece() -> None:
    conf = np.full(1000, 0.9)
    correct = np.arange(1000) < 600  # 60 % right at confidence 0.9
    assert expected_calibration_error(conf, correct) == pytest.approx(0.3)
    assert reliability(conf, correct)[0].accuracy == pytest.approx(0.6)


def test_abstain_summary_and_plot(tmp_path: Path) -> None:
    conf = [0.4, 0.4, 0.6, 1.0, 1.0]
    ok = [False, True, True, True, True]
    s = abstain_summary(conf, ok, 0.5)
    assert s["abstain_rate"] == pytest.approx(0.4)
    assert s["accuracy_kept"] == 1.0 and s["accuracy_uncertain"] == 0.5
    with pytest.raises(ValueError):
        reliability([0.5, 1.2], [True, False])
    png = plot_reliability(reliability(conf, ok), tmp_path / "rel.png", "t")
    assert png.stat().st_size > 5000


def test_report_marks_votes_below_the_threshold_uncertain() -> None:
    clf = api.load_model(None)
    fmap = load_feature_map(SAMPLE)
    seen = {}
    for below in (0.0, 0.5, 1.0):
        clf.params = dataclasses.replace(clf.params_, abstain_below=below)
        rep = api.classify(fmap.part_path(), fmap, model=clf)
        for f in rep.features:
            assert f.uncertain == (f.confidence < below)
            assert f.to_dict()["uncertain"] is f.uncertain
        seen[below] = [f.uncertain for f in rep.features]
    assert not any(seen[0.0])  # 0 never abstains; at 1.0 exactly the less-than-unanimous ones


def test_report_names_the_nearest_training_features() -> None:
    """k-NN transparency: the report lists the K_N nearest training features; under the k-NN vote their
    labels add up to the votes. With another learner (the bundled model's) the list is the same as the
    k-NN vote of the same model would name."""
    from ffc_cad.learning.recipe import with_recipe

    clf = api.load_model(None)
    fmap = load_feature_map(SAMPLE)
    rep = api.classify(fmap.part_path(), fmap, model=clf)
    knn = with_recipe(clf, dataclasses.replace(clf.params_, classifier="knn"))
    knn_rep = api.classify(fmap.part_path(), fmap, model=knn) if clf.learner_ is not None else rep
    known = set(clf.feature_ids_)
    for f, g in zip(rep.features, knn_rep.features):
        assert len(f.neighbours) == clf.params_.k_neighbors
        assert all(n["id"] in known for n in f.neighbours)
        assert f.neighbours == g.neighbours
        for c, v in g.votes.items():
            assert sum(n["label"] == c for n in g.neighbours) / clf.params_.k_neighbors == pytest.approx(v)
        assert f.to_dict()["neighbours"] == f.neighbours
