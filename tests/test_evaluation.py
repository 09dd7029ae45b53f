"""Evaluation: folds, leakage, metrics, report files and errors, on synthetic NumPy descriptors."""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from ffc_cad.errors import InputError
from ffc_cad.evaluation import (
    Config,
    check_class_counts,
    confusion,
    cross_validate,
    evaluate_data,
    from_descriptors,
    make_folds,
    recall_precision,
    run_evaluation,
)
from ffc_cad.evaluation.metrics import summarise
from ffc_cad.evaluation.vectors import single_init_bof_factory
from ffc_cad.learning.bof import BagOfFeatures
from ffc_cad.params import Params


@dataclass
class FakeDescriptor:
    pfh: np.ndarray
    th: np.ndarray
    keypoint_xyz: np.ndarray
    keypoints: np.ndarray
    timings: dict = field(default_factory=dict)
    shape: np.ndarray | None = None
    casting: np.ndarray | None = None


COUNTS = {"boss": 14, "rib": 12, "other": 10}


def synth(counts=COUNTS, k=25, d=12, n_th=8, seed=0, scale=1.0):
    """Separable synthetic features: class-specific PFH word mixtures and TH shapes."""
    rng = np.random.default_rng(seed)
    crng = np.random.default_rng(seed + 1000)  # the casting blocks: a stream of their own
    centres = rng.random((6, d)) * 4
    descs, labels, ids = [], [], []
    for ci, (c, n) in enumerate(counts.items()):
        for j in range(n):
            kk = int(k * scale) + int(rng.integers(0, 5))
            words = rng.choice(6, size=kk, p=np.roll([0.5, 0.3, 0.1, 0.05, 0.03, 0.02], 2 * ci))
            pfh = centres[words] + rng.normal(0, 0.2, (kk, d))
            th = rng.dirichlet(np.roll(np.linspace(8, 1, n_th), 2 * ci))
            xyz = rng.normal(0, 10, (kk, 3))
            shape = np.concatenate([rng.dirichlet(np.roll(np.linspace(6, 1, 9), 3 * ci)), rng.random(3) * 0.2 + 0.2 * ci])
            casting = crng.random(10) * 0.2 + 0.2 * ci
            descs.append(FakeDescriptor(pfh, th, xyz, np.arange(kk), {"keypoints": 0.01, "pfh": 0.02, "th": 0.001},
                                        shape, casting))
            labels.append(c)
            ids.append(f"part_{len(ids):04d}.step#{c}-{j}")
    return from_descriptors(descs, labels, ids)


class SpyCodebook(BagOfFeatures):
    """Records the exact PFH arrays each codebook was fitted on."""

    fitted: list[set[bytes]] = []

    def __init__(self, n_words, params):
        super().__init__(n_words, params.seed, 1)

    def fit(self, descriptors, y=None):
        SpyCodebook.fitted.append({np.ascontiguousarray(d).tobytes() for d in descriptors})
        return super().fit(descriptors)


def test_folds_are_stratified_and_partition():
    labels = ["boss"] * 23 + ["rib"] * 31 + ["other"] * 11
    folds = make_folds(labels, 5, seed=3)
    assert len(folds) == 5
    allt = np.sort(np.concatenate([f.test for f in folds]))
    assert np.array_equal(allt, np.arange(len(labels)))
    y = np.array(labels)
    for f in folds:
        assert not set(f.train) & set(f.test)
        assert len(f.train) + len(f.test) == len(labels)
        for c, n in (("boss", 23), ("rib", 31), ("other", 11)):
            assert abs((y[f.test] == c).sum() - n / 5) <= 1
    again = make_folds(labels, 5, seed=3)
    assert all(np.array_equal(a.test, b.test) for a, b in zip(folds, again))
    other = make_folds(labels, 5, seed=4)
    assert not all(np.array_equal(a.test, b.test) for a, b in zip(folds, other))


def test_codebook_never_sees_test_features():
    data = synth()
    folds = make_folds(data.labels, 4, seed=1)
    SpyCodebook.fitted = []
    cfgs = [Config("bof/knn", "bof", "knn", 5, 1.0, 0.0), Config("combined/knn/Nw7", "combined", "knn", 7, 1.0, 0.0)]
    cv = cross_validate(data, folds, cfgs, params=Params(), bof_factory=SpyCodebook)
    assert len(SpyCodebook.fitted) == 4 * 2  # one codebook per fold and N_w
    keys = [p.tobytes() for p in data.pfh]
    for n, f in enumerate(folds):
        for j, nw in enumerate((5, 7)):
            seen = SpyCodebook.fitted[2 * n + j]
            assert seen == {keys[i] for i in f.train}
            assert not seen & {keys[i] for i in f.test}
            ids = cv.codebook_ids[(f.index, nw)]
            assert set(ids) == {data.ids[i] for i in f.train}
            assert not set(ids) & {data.ids[i] for i in f.test}


def test_metrics_against_hand_made_confusion():
    classes = ["boss", "rib", "other"]
    m = np.array([[71, 4, 0], [1, 85, 1], [4, 4, 15]])  # the paper's Table 2(c)
    y_true, y_pred = [], []
    for i, t in enumerate(classes):
        for j, p in enumerate(classes):
            y_true += [t] * m[i, j]
            y_pred += [p] * m[i, j]
    got = confusion(y_true, y_pred, classes)
    assert np.array_equal(got, m)
    rec, prec, acc = recall_precision(got)
    np.testing.assert_allclose(rec, [71 / 75, 85 / 87, 15 / 23])
    np.testing.assert_allclose(prec, [71 / 76, 85 / 93, 15 / 16])
    assert acc == pytest.approx(171 / 185)
    # per fold: two folds, pooled = sum
    n = len(y_true)
    tests = [np.arange(0, n, 2), np.arange(1, n, 2)]
    r = summarise(y_true, tests, y_pred, classes)
    assert np.array_equal(r.confusion, m)
    assert sum(f.sum() for f in r.fold_confusions) == n
    d = r.to_dict()
    assert d["accuracy"] == pytest.approx(171 / 185)
    assert d["recall"]["other"] == pytest.approx(15 / 23)
    assert d["accuracy_mean"] == pytest.approx(np.mean(r.fold_accuracies))


def test_metrics_nan_for_empty_class():
    rec, prec, acc = recall_precision(np.array([[2, 0], [0, 0]]))
    assert rec[0] == 1 and np.isnan(rec[1]) and np.isnan(prec[1]) and acc == 1


def test_too_small_class_is_a_clear_error():
    labels = ["boss"] * 12 + ["rib"] * 12 + ["other"] * 3
    with pytest.raises(InputError) as e:
        check_class_counts(labels, 10, "ds")
    msg = str(e.value)
    assert "\n" not in msg and "'other' has 3" in msg and "10" in msg and msg.startswith("ds:")
    with pytest.raises(InputError, match="'other' has 3"):
        make_folds(labels, 10)
    data = synth({"boss": 12, "rib": 12, "other": 3})
    with pytest.raises(InputError, match="other"):
        evaluate_data(data, folds=10, report_dir="unused", bof_factory=single_init_bof_factory, progress=False)
    with pytest.raises(InputError, match="no labelled features"):
        check_class_counts([], 10)


def test_empty_dataset_folder(tmp_path):
    with pytest.raises(InputError, match="features.json"):
        run_evaluation(tmp_path, report_dir=tmp_path / "r", progress=False)
    with pytest.raises(InputError):
        run_evaluation(tmp_path / "missing", report_dir=tmp_path / "r", progress=False)


def _md_tables(text: str) -> dict[str, list[list[str]]]:
    """Markdown tables under each ### / ## heading: rows of cells (header included, rule excluded)."""
    out: dict[str, list[list[str]]] = {}
    head = None
    for line in text.splitlines():
        if line.startswith("#"):
            head = line.lstrip("#").strip()
        elif line.startswith("|") and head is not None:
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if all(re.fullmatch(r"-+", c) for c in cells):
                continue
            out.setdefault(head, []).append(cells)
    return out


def test_report_files_hold_report_json_numbers(tmp_path):
    data = synth()
    small = synth(scale=0.5)
    params = Params(n_words=5, k_neighbors=3)

    def describe_at(vpk):
        return data if vpk == 100 else small

    th_var = {"air-60": np.vstack([np.roll(t, 1) for t in data.th])}
    rep = evaluate_data(data, folds=3, seed=0, report_dir=tmp_path, params=params, th_variants=th_var,
                        describe_at=describe_at, sweep_densities=[200, 100], sweep_n_words=[2, 3, 4],
                        n_words_grid=(4,), bof_factory=single_init_bof_factory, progress=False, dataset_label="synthetic",
                        classifiers=("knn", "knn-std", "svm-rbf", "logreg-balanced"), shipped=False)
    for name in ("report.md", "report.json", "confusion.png", "sweep_bof.png", "sweep_combined.png", "visual_words.png"):
        assert (tmp_path / name).is_file() and (tmp_path / name).stat().st_size > 0, name
    js = json.loads((tmp_path / "report.json").read_text())
    assert js["table2"]["combined"]["accuracy"] == pytest.approx(rep["table2"]["combined"]["accuracy"])
    assert js["dataset"]["class_counts"] == COUNTS
    assert sum(map(sum, js["table2"]["bof"]["confusion"])) == sum(COUNTS.values())
    # every fold's test ids partition the features
    assert sorted(sum(js["fold_test_ids"], [])) == sorted(data.ids)
    tables = _md_tables((tmp_path / "report.md").read_text())
    for kind, title in (("bof", "(a) BoF feature vector"), ("th", "(b) TH feature vector"),
                        ("combined", "(c) Combined feature vector")):
        t = tables[title]
        r = js["table2"][kind]
        assert t[0] == ["True \\ Predicted", *js["classes"], "Recall"]
        for i, c in enumerate(js["classes"]):
            row = t[1 + i]
            assert row[0] == c
            assert [int(v) for v in row[1:-1]] == r["confusion"][i]
            assert float(row[-1]) == pytest.approx(r["recall"][c], abs=5e-4)
        prec = t[1 + len(js["classes"])]
        assert prec[0] == "Precision"
        assert [float(v) for v in prec[1:-1]] == pytest.approx([r["precision"][c] for c in js["classes"]], abs=5e-4)
        acc = t[2 + len(js["classes"])]
        assert acc[0] == "Accuracy" and float(acc[1]) == pytest.approx(r["accuracy"], abs=5e-4)
    sweep_t = tables["Figure 10: accuracy vs N_w and key point density — BoF feature vector (as the paper)"]
    sw = js["sweep"]
    assert [int(r[0]) for r in sweep_t[1:]] == sw["n_words"] == [2, 3, 4]
    for i, row in enumerate(sweep_t[1:]):
        assert [float(v) for v in row[1:3]] == pytest.approx(sw["accuracy"]["bof"][i], abs=5e-3)
        assert float(row[3]) == pytest.approx(sw["row_mean"]["bof"][i], abs=5e-3)
        assert float(row[4]) == pytest.approx(sw["row_std"]["bof"][i], abs=5e-3)
    assert sw["vertices_per_keypoint"] == [200, 100] and sw["relative_density"] == [0.5, 1.0]
    names = {r["name"] for r in js["comparison"]}
    assert {"combined/knn", "combined/svm-rbf", "combined/logreg-balanced", "combined/knn/air-60",
            "bof/knn/Nw4"} <= names
    assert js["timings"]["learning"]["pfh"] == pytest.approx(0.02)
    assert js["timings"]["identification"]["total"] > 0.031
    assert "Table 3: processing time" in (tmp_path / "report.md").read_text()
    assert js["table2"]["combined"]["accuracy_mean"] > 0.8  # separable synthetic classes
    assert rep["summary"].startswith(f"{len(data)} features")


def test_default_codebook_factory_runs():
    data = synth()
    folds = make_folds(data.labels, 3, seed=0)
    cv = cross_validate(data, folds, [Config("combined/knn", "combined", "knn", 5, 1.0, 0.0)], params=Params())
    assert cv.results["combined/knn"].accuracy > 0.7


def test_disk_cache_roundtrip(tmp_path):
    from ffc_cad.evaluation.cache import cache_key, load_part_entry, save_part
    from ffc_cad.mesh.surface import SurfaceMesh

    data = synth({"boss": 1, "rib": 1})
    v = np.random.default_rng(0).random((4, 3))
    mesh = SurfaceMesh(v, np.array([[0, 1, 2], [0, 2, 3]]), np.tile([0.0, 0.0, 1.0], (4, 1)), np.ones(4, np.int64))
    entries = [{"id": i, "label": lab, "descriptor": d, "mesh": mesh, "timings": {"pfh": 0.5}}
               for i, lab, d in zip(data.ids, data.labels, data.descriptors)]
    k1, k2 = cache_key(Params(), "abc"), cache_key(Params(vertices_per_keypoint=200), "abc")
    assert k1 != k2 and k1 != cache_key(Params(), "abd")
    save_part(tmp_path, k1, entries)
    back = load_part_entry(tmp_path, k1)
    assert [b["id"] for b in back] == data.ids and [b["label"] for b in back] == data.labels
    np.testing.assert_array_equal(back[1]["descriptor"].pfh, data.pfh[1])
    np.testing.assert_array_equal(back[0]["mesh"].triangles, mesh.triangles)
    assert back[0]["timings"] == {"pfh": 0.5}
    assert load_part_entry(tmp_path, k2) is None
    (tmp_path / f"{k1}.npz").write_bytes(b"garbage")
    assert load_part_entry(tmp_path, k1) is None


def test_cache_key_follows_what_describes_and_nothing_else():
    """A classifier setting leaves the key alone (the training set is not described again); every
    module the description runs through, from the part's reading to the descriptors, is in it."""
    import ast

    from ffc_cad.evaluation.cache import cache_key, code_files

    base = cache_key(Params(), "abc")
    assert cache_key(Params(vote_temperature=2.0, k_neighbors=9), "abc") == base
    assert cache_key(Params(target_edge_mm=0.7), "abc") != base
    root = Path(__file__).resolve().parents[1] / "ffc_cad"
    hashed = {f.resolve() for f in code_files()}

    def imported(path: Path) -> set[Path]:
        out = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("ffc_cad"):
                rel = Path(*node.module.split(".")[1:])
                for cand in (root / rel.with_suffix(".py"), root / rel / "__init__.py"):
                    if cand.is_file():
                        out.add(cand.resolve())
        return out

    # what the worker job and the feature sizing import, transitively (the errors, extras and the
    # settings' class hold no step of the computation)
    seen, todo = set(), [root / "featurejobs.py"]
    while todo:
        f = todo.pop()
        if f in seen:
            continue
        seen.add(f)
        todo += sorted(imported(f) - seen)
    exempt = {root / n for n in ("errors.py", "extras.py", "params.py", "featuremap.py", "fileio.py",
                                 "cad/_quiet.py", "__init__.py", "mesh/__init__.py", "cad/__init__.py")}
    missing = sorted(str(f.relative_to(root)) for f in seen - hashed - {e.resolve() for e in exempt})
    assert missing == []


def test_progress_bar_silent_without_terminal():
    import io

    from ffc_cad.evaluation.progress import ProgressBar

    s = io.StringIO()
    with ProgressBar(3, "x", stream=s) as b:
        b.update()
        b()
    assert s.getvalue() == ""
    s2 = io.StringIO()
    with ProgressBar(2, "y", enabled=True, stream=s2) as b:
        b.update(2)
    assert "2/2" in s2.getvalue()


def test_variant_parameters():
    from ffc_cad.evaluation.runner import sweep_params, th_variant_params
    from ffc_cad.evaluation.sweep import paper_densities
    from ffc_cad.params import ThicknessSign

    assert paper_densities(100) == [1000, 500, 333, 250, 200, 167, 143, 125, 111, 100]
    p = Params()
    assert sweep_params(p, 100) == p
    q = sweep_params(p, 1000)
    assert q.vertices_per_keypoint == 1000 and q.min_keypoints == 1
    assert sweep_params(p, 200).min_keypoints == 5
    v = th_variant_params(p)
    assert set(v) == {"air-60", "both-60", "material-30", "material-120"}
    assert v["air-60"].th_sign is ThicknessSign.AIR and v["material-120"].th_max_mm == 120.0


def test_run_evaluation_skips_unusable_features(tmp_path, monkeypatch):
    """run_evaluation end to end with the CAD stage faked: a too-small feature is left out and reported."""
    import ffc_cad.cad.reader as reader
    import ffc_cad.pipeline as pipeline
    from ffc_cad.evaluation.loading import clear_memo
    from ffc_cad.mesh.surface import SurfaceMesh

    data = synth({"boss": 4, "rib": 4, "other": 4}, d=375, n_th=50)
    rng = np.random.default_rng(1)
    by_id = {}
    for n, (fid, lab, d) in enumerate(zip(data.ids, data.labels, data.descriptors)):
        part = f"p{n % 3}.step"
        by_id[(part, f"{lab}-{n}")] = d
    for p in range(3):
        mine = [f for (part, f) in by_id if part == f"p{p}.step"]
        feats = [{"id": f, "faces": [f"Face{i + 1}"], "label": f.split("-")[0]} for i, f in enumerate(mine)]
        if p == 0:
            feats.append({"id": "tiny-1", "faces": ["Face99"], "label": "boss"})
        (tmp_path / f"p{p}.features.json").write_text(json.dumps({"format": "ffc-features/1", "part": f"p{p}.step", "features": feats}))

    class Described:
        def __init__(self, feature, descriptor):
            k = len(descriptor.pfh)
            n = rng.normal(size=(k, 3))
            self.feature, self.descriptor, self.timings = feature, descriptor, {"tessellate": 0.1}
            self.mesh = SurfaceMesh(rng.normal(0, 5, (k, 3)), np.array([[0, 1, 2]]), n / np.linalg.norm(n, axis=1, keepdims=True),
                                    np.ones(k, np.int64))
            descriptor.keypoints = np.arange(k)
            descriptor.shape = np.full(12, 0.5)  # the shipped model reads this block; equal for all: neutral
            descriptor.casting = np.full(10, 0.5)  # likewise

    # the CAD stage is faked at the worker boundary: the real training loader (checks, skip reporting)
    # runs, but each feature job returns its synthetic descriptor instead of meshing in a worker
    import contextlib

    import ffc_cad.featurejobs as featurejobs
    from ffc_cad.workers import JobOutcome

    from types import SimpleNamespace

    def fake_jobs(part, features, params, folder, where, keep_mesh=True, prefix=""):
        return [SimpleNamespace(part=Path(where).name, feat=f, edge_mm=0.5, area_mm2=1.0) for f in features]

    def fake_run(pool, jobs, on_done=None):
        out = []
        for j, job in enumerate(jobs):
            part_name, feat = job.part, job.feat
            if feat.id.startswith("tiny"):
                res = JobOutcome(error=f"{part_name}: feature {feat.id!r}: feature mesh too small")
            else:
                d = Described(feat, by_id[(part_name, feat.id)])
                res = JobOutcome(value=featurejobs.FeatureResultData(d.mesh, len(d.mesh.vertices), {},
                                                                      d.descriptor, d.timings), attempt="fake")
            out.append(res)
            if on_done is not None:
                on_done(j, res)
        return out

    monkeypatch.setattr(featurejobs, "feature_jobs", fake_jobs)
    monkeypatch.setattr(featurejobs, "run_feature_jobs", fake_run)
    monkeypatch.setattr(pipeline, "worker_pool", lambda *a, **k: contextlib.nullcontext())
    monkeypatch.setattr(reader, "load_part", lambda path: type("Part", (), {"n_faces": 100})())
    clear_memo()
    rep = run_evaluation(tmp_path, folds=3, report_dir=tmp_path / "rep", params=Params(n_words=5), progress=False,
                         n_words_grid=(4,), classifiers=("knn", "svm-rbf"))
    clear_memo()
    assert rep["dataset"]["n_features"] == 12
    assert [s["id"] for s in rep["dataset"]["skipped"]] == ["p0.step#tiny-1"]
    assert "too small" in (tmp_path / "rep" / "report.md").read_text()
    assert {"combined/knn/air-60", "th/svm-rbf/material-120"} <= {r["name"] for r in rep["comparison"]}
    assert rep["shipped"]["accuracy"] > 0.5
    cal = rep["shipped"]["calibration"]  # out-of-fold confidences: bins cover every feature, ECE in [0, 1]
    assert sum(b["count"] for b in cal["bins"]) == 12 and 0.0 <= cal["ece"] <= 1.0
    assert 0.0 <= cal["abstain"]["abstain_rate"] <= 1.0
    assert "Expected calibration error" in (tmp_path / "rep" / "report.md").read_text()
    assert (tmp_path / "rep" / "report.json").is_file()


def test_small_class_fails_before_any_description(tmp_path, monkeypatch):
    import ffc_cad.pipeline as pipeline

    feats = [{"id": f"b{i}", "faces": [f"Face{i + 1}"], "label": "boss"} for i in range(12)]
    feats += [{"id": f"r{i}", "faces": [f"Face{i + 20}"], "label": "rib"} for i in range(4)]
    (tmp_path / "a.features.json").write_text(json.dumps({"format": "ffc-features/1", "part": "a.step", "features": feats}))

    def boom(*a, **k):
        raise AssertionError("described although the class check must fail first")

    monkeypatch.setattr(pipeline, "describe_part_features", boom)
    with pytest.raises(InputError, match=r"class 'rib' has 4 \(need at least 10"):
        run_evaluation(tmp_path, folds=10, report_dir=tmp_path / "r", progress=False)


def test_rows_name_their_vector_and_the_shipped_row_is_the_bundled_recipe(tmp_path):
    """The shipped vector and learner's row (vectors built fold by fold) == the bundled model's recipe fitted per fold."""
    from ffc_cad.api import load_model, model_params
    from ffc_cad.learning.classifier import FeatureClassifier

    bundled = model_params(load_model())
    data = synth({"boss": 12, "rib": 12, "other": 12}, d=bundled.pfh_dim, n_th=bundled.th_bins)
    rep = evaluate_data(data, folds=3, seed=2, report_dir=tmp_path, params=bundled, n_words_grid=(),
                        classifiers=("knn",), progress=False)
    rows = {r["name"]: r for r in rep["comparison"]}
    th = "TH" if bundled.th_weight == 1 else f"{bundled.th_weight:g}·TH"
    assert rows["combined+shape/knn"]["config"]["vector"] == f"[BoF | {th} | {bundled.shape_weight:g}·shape]"
    assert rows["combined+shape/knn"]["config"]["k_neighbors"] == bundled.k_neighbors
    if bundled.casting_weight:
        row = rows[f"combined+shape+casting/{bundled.classifier}"]
        cw = "casting" if bundled.casting_weight == 1 else f"{bundled.casting_weight:g}·casting"
        assert row["config"]["vector"] == f"[BoF | {th} | {bundled.shape_weight:g}·shape | {cw}]"
    else:
        row = rows[f"combined+shape/{bundled.classifier}"]
        assert row["config"]["vector"] == f"[BoF | {th} | {bundled.shape_weight:g}·shape]"
    assert rows["bof/knn"]["config"]["vector"] == "[BoF]" and rows["th/knn"]["config"]["vector"] == "[TH]"
    # independently: the bundled recipe fitted on each fold's training features
    pred = np.empty(len(data), dtype=object)
    for f in make_folds(data.labels, 3, seed=2):
        clf = FeatureClassifier(bundled).fit([data.descriptors[i] for i in f.train], [data.labels[i] for i in f.train])
        pred[f.test] = clf.predict([data.descriptors[i] for i in f.test])
    expected = confusion(data.labels, list(pred), row["classes"])
    assert row["confusion"] == expected.tolist() == rep["shipped"]["confusion"]
    assert row["accuracy"] == rep["shipped"]["accuracy"]


def test_paper_mode_has_no_shape_rows(tmp_path):
    data = synth()
    paper = Params(k_neighbors=3, shape_weight=0.0, casting_weight=0.0, classifier="knn")
    rep = evaluate_data(data, folds=3, seed=0, report_dir=tmp_path, params=paper,
                        n_words_grid=(), classifiers=("knn",), progress=False, shipped=False)
    assert not [r for r in rep["comparison"] if "shape" in r["config"]["kind"]]
    assert rep["table2"]["combined"]["config"]["vector"] == "[BoF | TH]"
    assert rep["table2"]["combined"]["config"]["k_neighbors"] == 3


def test_evaluation_loader_rejects_a_bad_face_reference_like_train(tmp_path, monkeypatch):
    """The evaluation reads data with the training loader: a map naming a face the part lacks is an error."""
    import ffc_cad.cad.reader as reader
    import ffc_cad.pipeline as pipeline
    from ffc_cad.evaluation.loading import clear_memo, load_eval_data

    feats = [{"id": "b1", "faces": ["Face1"], "label": "boss"}, {"id": "r1", "faces": ["Face40"], "label": "rib"}]
    (tmp_path / "a.features.json").write_text(json.dumps({"format": "ffc-features/1", "part": "a.step",
                                                          "features": feats}))
    monkeypatch.setattr(reader, "load_part", lambda path: type("Part", (), {"n_faces": 10})())
    monkeypatch.setattr(pipeline, "describe_part_features", lambda *a, **k: pytest.fail("described a bad map"))
    monkeypatch.setenv("FFC_WORKERS", "1")  # the fakes live in this process
    clear_memo()
    with pytest.raises(InputError, match="Face40"):
        load_eval_data(tmp_path, Params())


def test_feature_kinds_come_from_the_maps_and_the_synth_manifest(tmp_path):
    from ffc_cad.evaluation.holdout import feature_kinds

    (tmp_path / "a.features.json").write_text(json.dumps({"format": "ffc-features/1", "part": "../x/a.stp", "features": [
        {"id": "boss-1", "faces": ["Face1"], "label": "boss", "kind": "eye lug"},
        {"id": "rib-1", "faces": ["Face2"], "label": "rib"}]}))
    (tmp_path / "manifest.json").write_text(json.dumps({"records": [
        {"step": "part_0001.step", "kinds": {"other-1": "other-lug"}}]}))
    (tmp_path / "broken.features.json").write_text("{")  # the description reports it; here it is skipped
    assert feature_kinds(tmp_path) == {"a.stp#boss-1": "eye lug", "part_0001.step#other-1": "other-lug"}


def test_holdout_report_names_the_kind_of_each_misclassified_feature(tmp_path):
    from ffc_cad.evaluation.holdout import score_described
    from ffc_cad.learning.classifier import FeatureClassifier
    from ffc_cad.pipeline import DatasetDescriptors

    params = Params(classifier="knn", casting_weight=0.0)
    train = synth({"boss": 10, "rib": 10, "other": 10}, d=params.pfh_dim, n_th=params.th_bins, seed=3)
    test = synth({"boss": 6, "rib": 6, "other": 6}, d=params.pfh_dim, n_th=params.th_bins, seed=4)
    clf = FeatureClassifier(params).fit(train.descriptors, train.labels)
    # swap two labels so that at least two features are wrong, whatever the model predicts
    pred = [str(p) for p in clf.predict(test.descriptors)]
    labels = list(test.labels)
    wrong = [i for i in range(len(labels)) if labels[i] != pred[i]]
    for i in range(2):
        if i not in wrong:
            labels[i] = next(c for c in ("boss", "rib", "other") if c != pred[i])
    data = DatasetDescriptors(list(test.descriptors), labels, list(test.ids), [0] * len(labels), [{}] * len(labels), [])
    kinds = {test.ids[0]: "kind-zero"}
    rep = score_described(clf, data, model_name="m", dataset="d", report_dir=tmp_path, kinds=kinds)
    assert rep["features"][0]["kind"] == "kind-zero" and "kind" not in rep["features"][1]
    md = (tmp_path / "holdout.md").read_text()
    assert f"- `{test.ids[0]}`: {labels[0]} -> {pred[0]} (kind-zero)" in md
    assert f"- `{test.ids[1]}`: {labels[1]} -> {pred[1]}\n" in md
    assert json.loads((tmp_path / "holdout.json").read_text())["features"][0]["kind"] == "kind-zero"
