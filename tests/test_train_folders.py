"""Training on several dataset folders (generated + labelled real parts) and the leave-one-part-out split.

Real files: the bundled samples (three parts, nine labelled features) split over two folders.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import ffc_cad
from ffc_cad.errors import InputError
from ffc_cad.evaluation.lopo import leave_one_part_out, part_folds, part_of
from ffc_cad.params import Params

SAMPLES = Path(__file__).resolve().parents[1] / "samples"
FFC = [sys.executable, "-m", "ffc_cad"]


def _copy(names: list[str], folder: Path) -> Path:
    folder.mkdir()
    for n in names:
        shutil.copy(SAMPLES / f"{n}.features.json", folder)
        shutil.copy(SAMPLES / f"{n}.step", folder)
    return folder


@pytest.fixture(scope="module")
def two_folders(tmp_path_factory) -> tuple[Path, Path, Path]:
    root = tmp_path_factory.mktemp("folders")
    return (_copy(["bracket", "housing"], root / "first"), _copy(["lever"], root / "second"),
            _copy(["bracket", "housing", "lever"], root / "all"))


def test_several_folders_train_as_their_union(two_folders, tmp_path):
    first, second, union = two_folders
    params = Params(k_neighbors=1)
    pooled = ffc_cad.train([first, second], params=params, out=tmp_path / "m.npz", workers=1)
    single = ffc_cad.train(union, params=params, workers=1)
    # same features in the same order: the same codebook and the same training vectors
    np.testing.assert_array_equal(pooled.bof_.codebook_, single.bof_.codebook_)
    np.testing.assert_array_equal(pooled.vectors_, single.vectors_)
    assert [str(c) for c in pooled.classes_[pooled.labels_]] == [str(c) for c in single.classes_[single.labels_]]
    meta = ffc_cad.load_model(tmp_path / "m.npz").metadata_
    assert meta["datasets"] == [{"folder": "first", "n_features": 6, "class_counts": {"boss": 2, "other": 2, "rib": 2}},
                                {"folder": "second", "n_features": 3, "class_counts": {"boss": 2, "rib": 1}}]
    assert meta["class_counts"] == {"boss": 4, "other": 2, "rib": 3}
    assert meta["dataset"] == "first + second"
    assert pooled.feature_ids_[0] == "first/bracket.step#boss-1" and pooled.feature_ids_[-1] == "second/lever.step#rib-1"
    assert single.feature_ids_[0] == "bracket.step#boss-1"


def test_folder_given_twice_is_refused(two_folders):
    first, _, _ = two_folders
    with pytest.raises(InputError, match="given twice"):
        ffc_cad.train([first, first / "."], workers=1)


def test_cli_trains_on_two_folders_and_a_missing_part_is_one_line(two_folders, tmp_path):
    first, second, _ = two_folders
    model = tmp_path / "m.npz"
    res = subprocess.run([*FFC, "train", str(first), str(second), "--out", str(model), "--workers", "1"],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    assert "trained on 9 features (boss 4, other 2, rib 3)" in res.stdout
    broken = _copy(["lever"], tmp_path / "broken")
    (broken / "lever.step").unlink()
    out = tmp_path / "m2.npz"
    res = subprocess.run([*FFC, "train", str(first), str(broken), "--out", str(out), "--workers", "1"],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 2, (res.stdout, res.stderr)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "lever.step" in lines[0], res.stderr
    assert not out.exists()


def test_part_folds_hold_out_whole_parts():
    ids = ["a.step#boss-1", "b.step#rib-1", "a.step#rib-2", "c.step#x", "b.step#other-1"]
    folds = part_folds(ids)
    assert [f.part for f in folds] == ["a.step", "b.step", "c.step"]
    assert sorted(np.concatenate([f.test for f in folds]).tolist()) == list(range(len(ids)))
    for f in folds:
        assert {part_of(ids[i]) for i in f.test} == {f.part}
        assert f.part not in {part_of(ids[i]) for i in f.train}
        assert len(f.train) + len(f.test) == len(ids)
    assert part_of("dir/x#y.step#f-1") == "dir/x#y.step"


def test_leave_one_part_out_never_trains_on_the_held_out_part(two_folders):
    from ffc_cad.pipeline import describe_dataset

    first, second, union = two_folders
    params = Params(k_neighbors=1, classifier="knn")
    base = describe_dataset(first, params, workers=1)
    held = describe_dataset(union, params, workers=1)
    res = leave_one_part_out((base.descriptors, base.labels), (held.descriptors, held.labels, held.ids), params)
    assert [f["part"] for f in res["folds"]] == ["bracket.step", "housing.step", "lever.step"]
    for fold in res["folds"]:
        assert fold["train_ids_held"] and all(part_of(i) != fold["part"] for i in fold["train_ids_held"])
        assert fold["n_train"] == len(base.labels) + len(held.labels) - fold["n_test"]
    assert len(res["predicted"]) == len(held.labels) and all(res["predicted"])
    # the lever is in neither the base set nor its fold's training set, so its prediction is that of a
    # model trained on the other parts only
    from ffc_cad.learning.classifier import FeatureClassifier

    rows = [i for i, fid in enumerate(held.ids) if part_of(fid) == "lever.step"]
    others = [i for i in range(len(held.ids)) if i not in rows]
    ref = FeatureClassifier(params).fit(base.descriptors + [held.descriptors[i] for i in others],
                                        base.labels + [held.labels[i] for i in others])
    assert [res["predicted"][i] for i in rows] == list(ref.predict([held.descriptors[i] for i in rows]))
