"""Model files: round trip, and every damaged / foreign / pickled file raises ModelError."""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

from ffc_cad.descriptors import FeatureDescriptor
from ffc_cad.errors import ModelError
from ffc_cad.learning import FeatureClassifier, load_model, save_model
from ffc_cad.params import Params


def _dataset(names: list[str], per: int, seed: int) -> tuple[list[FeatureDescriptor], list[str]]:
    """Toy descriptors: class-specific PFH bin ranges and TH peaks."""
    rng = np.random.default_rng(seed)
    descs, labels = [], []
    for kind, name in enumerate(names):
        for _ in range(per):
            k = int(rng.integers(30, 60))
            pfh = rng.random((k, 375)) * 0.1
            pfh[:, 100 * kind:100 * kind + 20] += rng.random((k, 20))
            th = np.exp(-0.5 * ((np.arange(50) - (10 + 12 * kind)) / 2.0) ** 2) + rng.random(50) * 0.01
            descs.append(FeatureDescriptor(np.arange(k), np.zeros((k, 3)), pfh / pfh.sum(1, keepdims=True),
                                           th / th.sum(), {}))
            labels.append(name)
    return descs, labels


@pytest.fixture(scope="module")
def fitted() -> tuple[FeatureClassifier, list]:
    train, y = _dataset(["boss", "other", "rib"], per=4, seed=0)
    clf = FeatureClassifier(Params(n_words=6, th_weight=0.5, k_neighbors=3, shape_weight=0.0, casting_weight=0.0,
                                   classifier="knn"))
    clf.fit(train, y, feature_ids=[f"part{i}/Face{i + 1}" for i in range(len(y))], metadata={"note": "toy"})
    test, _ = _dataset(["boss", "other", "rib"], per=3, seed=5)
    return clf, test


def _members(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as zf:
        return {n: zf.read(n) for n in zf.namelist()}


def _write(path: Path, members: dict[str, bytes]) -> Path:
    with zipfile.ZipFile(path, "w") as zf:
        for n, data in members.items():
            zf.writestr(n, data)
    return path


def test_round_trip(tmp_path: Path, fitted) -> None:
    clf, test = fitted
    path = tmp_path / "model.npz"
    save_model(clf, path)
    back = load_model(path)
    assert np.array_equal(back.predict(test), clf.predict(test))
    assert np.array_equal(back.votes(test), clf.votes(test))
    assert np.array_equal(back.bof_.codebook_, clf.bof_.codebook_)
    assert back.get_params() == clf.get_params()
    assert back.feature_ids_ == clf.feature_ids_ and back.metadata_ == {"note": "toy"}
    assert list(back.classes_) == ["boss", "other", "rib"]
    meta = json.loads(_members(path)["model.json"])
    assert meta["format"] == "ffc-model" and meta["schema_version"] == 3
    assert meta["params"] == clf.params_.to_dict()  # the parameters, stored once
    assert not {"estimator", "n_words", "k_neighbors", "th"} & set(meta)
    assert meta["params"]["pfh_radius_mm"] == 2.5 and "ffc_cad" in meta["created_with"]
    with np.load(path, allow_pickle=False) as npz:  # .npz-compatible
        assert npz["vectors"].shape == (12, 56)
    assert [p.name for p in tmp_path.iterdir()] == ["model.npz"]  # atomic: no leftovers
    save_model(back, tmp_path / "again.npz")
    assert np.array_equal(load_model(tmp_path / "again.npz").predict(test), clf.predict(test))


def _npy(arr: np.ndarray, allow_pickle: bool = False) -> bytes:
    buf = io.BytesIO()
    np.save(buf, arr, allow_pickle=allow_pickle)
    return buf.getvalue()


def _cases(good: dict[str, bytes]) -> dict[str, dict[str, bytes]]:
    meta = json.loads(good["model.json"])
    cases = {}
    cases["no model.json"] = {k: v for k, v in good.items() if k != "model.json"}
    cases["malformed JSON"] = {**good, "model.json": b"{not json"}
    cases["json not object"] = {**good, "model.json": b"[1, 2]"}
    cases["foreign format"] = {**good, "model.json": json.dumps({**meta, "format": "other-tool"}).encode()}
    cases["schema 1"] = {**good, "model.json": json.dumps({**meta, "schema_version": 1}).encode()}
    no_classes = {k: v for k, v in meta.items() if k != "classes"}
    cases["missing classes"] = {**good, "model.json": json.dumps(no_classes).encode()}
    for name, value in (("th_sign", "bogus"), ("k_neighbors", 0), ("n_words", "x"), ("pfh_bins", [5, 5]),
                        ("no_such_param", 1)):
        bad = {**meta, "params": {**meta["params"], name: value}}
        cases[f"bad param {name}"] = {**good, "model.json": json.dumps(bad).encode()}
    cases["no params"] = {**good, "model.json": json.dumps({k: v for k, v in meta.items() if k != "params"}).encode()}
    wrong_n_words = {**meta, "params": {**meta["params"], "n_words": 7}}  # valid, but not the codebook's size
    cases["params do not fit arrays"] = {**good, "model.json": json.dumps(wrong_n_words).encode()}
    cases["missing array"] = {k: v for k, v in good.items() if k != "vectors.npy"}
    cases["truncated array"] = {**good, "codebook.npy": good["codebook.npy"][:60]}
    cases["not npy"] = {**good, "labels.npy": b"hello world"}
    cases["ill-shaped"] = {**good, "labels.npy": _npy(np.zeros(3, np.int64))}
    cases["label out of range"] = {**good, "labels.npy": _npy(np.full(12, 9, np.int64))}
    cases["string array"] = {**good, "vectors.npy": _npy(np.array(["a", "b"]))}
    cases["pickled array"] = {**good, "vectors.npy": _npy(np.array([{"x": 1}], dtype=object), allow_pickle=True)}
    return cases


def test_damaged_files_raise_model_error(tmp_path: Path, fitted) -> None:
    clf, _ = fitted
    good_path = tmp_path / "good.npz"
    save_model(clf, good_path)
    good = _members(good_path)
    for name, members in _cases(good).items():
        path = _write(tmp_path / f"{name.replace(' ', '_')}.npz", members)
        with pytest.raises(ModelError) as err:
            load_model(path)
        msg = str(err.value)
        assert str(path) in msg and "\n" not in msg, name
    assert "pickled" in str(pytest.raises(ModelError, load_model, tmp_path / "pickled_array.npz").value)


def test_missing_and_non_zip(tmp_path: Path) -> None:
    with pytest.raises(ModelError, match="not found"):
        load_model(tmp_path / "absent.npz")
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"PK\x03\x04 this is not really a zip")
    with pytest.raises(ModelError):
        load_model(junk)
    text = tmp_path / "model.json"
    text.write_text("{}")
    with pytest.raises(ModelError, match="not a model file"):
        load_model(text)
    with pytest.raises(ModelError):
        load_model(tmp_path)  # a folder


def test_pickle_never_loaded(tmp_path: Path, fitted, monkeypatch) -> None:
    clf, _ = fitted
    path = tmp_path / "m.npz"
    save_model(clf, path)
    import pickle

    def boom(*a, **k):
        raise AssertionError("pickle used")

    monkeypatch.setattr(pickle, "load", boom)
    monkeypatch.setattr(pickle, "loads", boom)
    load_model(path)


def test_unfitted_cannot_be_saved(tmp_path: Path) -> None:
    with pytest.raises(ValueError):
        save_model(FeatureClassifier(), tmp_path / "x.npz")


def test_same_model_same_bytes(tmp_path) -> None:
    """The bundled model is rebuilt reproducibly: saving the same fit twice gives identical files."""
    import time

    from ffc_cad.descriptors import FeatureDescriptor
    from ffc_cad.learning.classifier import FeatureClassifier

    rng = np.random.default_rng(0)
    descs = [FeatureDescriptor(np.arange(20), rng.random((20, 3)), rng.dirichlet(np.ones(375), 20),
                               rng.dirichlet(np.ones(50)), {}, casting=rng.random(10)) for _ in range(6)]
    labels = ["boss", "rib", "other"] * 2
    a, b = tmp_path / "a.npz", tmp_path / "b.npz"
    p = Params(n_words=3, shape_weight=0.0)
    save_model(FeatureClassifier(p).fit(descs, labels), a)
    time.sleep(2.1)  # a zip member time stamp has 2 s resolution
    save_model(FeatureClassifier(p).fit(descs, labels), b)
    assert a.read_bytes() == b.read_bytes()


@pytest.mark.parametrize("field, stored, meant", [
    # trained with the plain normal sum as the feature's up (0.25: never switch)
    ("up_switch", 0.05, 0.25),
    # cast its thickness rays th_max_mm far, whatever the default has become
    ("casting_reach", 2.0, 0.0),
])
def test_a_model_from_before_a_field_describes_as_it_was_trained(tmp_path: Path, field: str, stored: float,
                                                                  meant: float) -> None:
    """A file written before a describing field existed loads with what it was trained with, not with
    today's default; a file that holds the field keeps its value."""
    train, y = _dataset(["boss", "other", "rib"], per=4, seed=0)
    clf = FeatureClassifier(Params(n_words=6, k_neighbors=3, shape_weight=0.0, casting_weight=0.0, classifier="knn",
                                   **{field: stored})).fit(train, y)
    path = tmp_path / "m.npz"
    save_model(clf, path)
    assert getattr(load_model(path).params_, field) == stored
    members = _members(path)
    meta = json.loads(members["model.json"])
    del meta["params"][field]
    old = _write(tmp_path / "old.npz", {**members, "model.json": json.dumps(meta).encode()})
    assert getattr(load_model(old).params_, field) == meant
