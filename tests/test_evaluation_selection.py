"""Nested cross-validation of the learners: folds grouped by part, no leakage of the outer test fold, the winner."""

from __future__ import annotations

import numpy as np
import pytest

from ffc_cad.evaluation import selection
from ffc_cad.evaluation.data import EvalData
from ffc_cad.params import Params


def _data(n_parts: int = 12, seed: int = 0) -> EvalData:
    """Per part two features of each class; the casting block alone separates the classes."""
    rng = np.random.default_rng(seed)
    ids, labels, pfh, th, shape, cast = [], [], [], [], [], []
    for part in range(n_parts):
        for j, lab in enumerate(["boss", "rib", "other"] * 2):
            c = ["boss", "rib", "other"].index(lab)
            ids.append(f"p{part:02d}.step#{lab}-{j}")
            labels.append(lab)
            x = rng.random((15, 375))
            pfh.append(x / x.sum(axis=1, keepdims=True))  # no class signal in the PFHs ...
            t = rng.random(50)
            th.append(t / t.sum())                         # ... nor in TH or shape
            shape.append(0.2 * rng.random(12))
            cast.append(np.clip(0.4 * c + 0.05 * rng.random(10), 0, 1))
    n = len(ids)
    return EvalData(ids, labels, pfh, np.array(th), [np.zeros((0, 3))] * n, [{}] * n, shape=np.array(shape),
                    casting=np.array(cast))


@pytest.fixture
def small_grids(monkeypatch):
    monkeypatch.setattr(selection, "_GRIDS", {
        "knn": ([{"k_neighbors": 3}], (0.0, 5.0)),
        "random-forest": ([{"n_estimators": 30}], (0.0, 1.0)),
        "svm": ([{"svm_c": 10.0}], (0.0,)),
        "gradient-boosting": ([{"n_estimators": 20}], (0.0,)),
    })


def test_grouped_folds_keep_parts_together():
    d = _data()
    groups = selection.part_groups(d.ids)
    assert groups.max() + 1 == 12
    folds = selection.grouped_folds(d.labels, groups, 4, seed=0)
    seen = np.concatenate([te for _, te in folds])
    assert sorted(seen) == list(range(len(d)))
    for tr, te in folds:
        assert not set(groups[tr]) & set(groups[te])


def test_nested_selection_scores_families_and_picks_the_casting_block(small_grids, monkeypatch):
    d = _data()
    # spy: which features each codebook is fitted on, to check no outer test feature reaches an inner fit
    fits = []
    real = selection.fold_bof_vectors

    def spy(pfhs, ids, train, test, n_words, params, bof_factory=None):
        fits.append((set(int(i) for i in train), set(int(i) for i in test)))
        return real(pfhs, ids, train, test, n_words, params, bof_factory)

    monkeypatch.setattr(selection, "fold_bof_vectors", spy)
    res = selection.nested_selection(d, Params(n_words=4, codebook_n_init=1), outer=3, inner=2, seed=0,
                                     reference=Params(n_words=4, codebook_n_init=1, casting_weight=0.0))
    assert set(res["families"]) == set(selection.FAMILIES)
    knn = res["families"]["knn"]
    # only the casting block carries the class: the inner loop must choose it in every outer fold
    assert all("casting_weight=5" in c for c in knn["chosen_per_fold"])
    assert knn["accuracy"] == 1.0 and res["reference"]["accuracy"] < 0.7
    assert res["winner"] == max(selection.FAMILIES, key=lambda f: (res["families"][f]["accuracy"],
                                                                  -selection.FAMILIES.index(f)))
    assert res["chosen"]["recipe"]["classifier"] == res["winner"]
    for fam in res["families"].values():  # the out-of-fold confidences are calibrated against correctness
        cal = fam["calibration"]
        assert 0.0 <= cal["ece"] <= 1.0 and sum(b["count"] for b in cal["bins"]) == len(d)
    assert res["families"]["knn"]["calibration"]["abstain"]["accuracy_kept"] == 1.0
    # per outer fold: 2 inner codebooks on subsets of the outer training part, then the outer one
    outer = [f for f in fits if len(f[0]) + len(f[1]) == len(d)]
    assert len(outer) >= 3
    for tr, te in outer[:3]:
        inner = [f for f in fits if f[0] | f[1] == tr]
        assert len(inner) == 2 and all(not (a | b) & te for a, b in inner)


def _write_manifest(folder, ids, kinds):
    """A minimal ``ffc synth`` manifest giving each feature id its kind."""
    import json

    records = {}
    for i, k in zip(ids, kinds):
        step, fid = i.split("#")
        records.setdefault(step, {"step": step, "kinds": {}})["kinds"][fid] = k
    (folder / "manifest.json").write_text(json.dumps({"records": list(records.values())}))


def test_kind_groups_keep_every_kind_on_one_side_of_outer_and_inner_folds(tmp_path, small_grids, monkeypatch):
    d = _data()
    # two kinds per class, each on every part: grouping by part would put every kind on both sides
    kinds = [f"{lab}-{'ab'[j // 3]}" for i, lab in zip(range(len(d)), d.labels) for j in [int(d.ids[i][-1])]]
    _write_manifest(tmp_path, d.ids, kinds)
    groups = selection.kind_groups(d.ids, tmp_path)
    assert len(set(groups)) == 6
    assert all(len({kinds[i] for i in np.flatnonzero(groups == g)}) == 1 for g in set(groups))
    splits = []
    real = selection.fold_bof_vectors

    def spy(pfhs, ids, train, test, n_words, params, bof_factory=None):
        splits.append((np.asarray(train), np.asarray(test)))
        return real(pfhs, ids, train, test, n_words, params, bof_factory)

    monkeypatch.setattr(selection, "fold_bof_vectors", spy)
    res = selection.nested_selection(d, Params(n_words=4, codebook_n_init=1), outer=2, inner=2, seed=0,
                                     groups=groups, grouping=selection.Grouping.FEATURE_KIND)
    assert res["grouped_by"] == "feature kind" and res["n_groups"] == 6 and res["n_parts"] == 12
    assert len(splits) >= 2 * (2 + 1)
    for tr, te in splits:  # no kind is both trained on and scored, in any inner or outer split
        assert not {kinds[i] for i in tr} & {kinds[i] for i in te}
    # every split by part instead shares kinds between its sides
    by_part = selection.grouped_folds(d.labels, selection.part_groups(d.ids), 2, seed=0)
    assert all({kinds[i] for i in tr} & {kinds[i] for i in te} for tr, te in by_part)


def test_kind_groups_need_the_generator_manifest(tmp_path):
    d = _data(n_parts=2)
    with pytest.raises(ValueError, match="no manifest"):
        selection.kind_groups(d.ids, tmp_path)
    _write_manifest(tmp_path, d.ids[:-1], ["boss-x"] * (len(d) - 1))
    with pytest.raises(ValueError, match="no feature kind for 1 features"):
        selection.kind_groups(d.ids, tmp_path)
    with pytest.raises(ValueError, match="needs the groups"):
        selection.nested_selection(d, Params(), grouping=selection.Grouping.FEATURE_KIND)


def test_the_selection_fits_a_temperature_to_each_learners_out_of_fold_votes(small_grids):
    d = _data()
    shipped = Params(n_words=4, codebook_n_init=1, classifier="gradient-boosting", n_estimators=20,
                     vote_temperature=3.0)
    res = selection.nested_selection(d, Params(n_words=4, codebook_n_init=1, vote_temperature=3.0), outer=3,
                                     inner=2, seed=0, shipped=shipped)
    assert "temperature" not in res["families"]["knn"]  # a neighbour count is not tempered
    ship = res["shipped"]  # the fixed shipped recipe: scored, and its untempered votes given a temperature
    assert ship["recipe"]["classifier"] == "gradient-boosting" and ship["recipe"]["vote_temperature"] == 1.0
    assert 0.05 <= ship["temperature"] <= 20.0 and len(ship["fold_accuracy"]) == 3
    assert ship["accuracy"] == 1.0  # the casting block carries the class
    assert sum(b["count"] for b in ship["calibration_tempered"]["bins"]) == len(d)
    for f in ("random-forest", "svm", "gradient-boosting"):
        fam = res["families"][f]
        assert 0.05 <= fam["temperature"] <= 20.0 and len(fam["temperature_per_fold"]) == 3
        cal = fam["calibration_tempered"]
        assert sum(b["count"] for b in cal["bins"]) == len(d)
    # the candidates' votes are untempered whatever the base's default: the recipe carries T = 1
    assert res["chosen"]["recipe"]["vote_temperature"] == 1.0
