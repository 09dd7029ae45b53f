"""``ffc batch`` for real: generated parts, local worker processes and a Dask LocalCluster on 127.0.0.1.

Checks labels against ``ffc classify`` itself, resuming, fault isolation (corrupt, hung, crashing
parts), and a batch killed with SIGKILL half-way and re-run.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ffc_cad import cli
from ffc_cad.batch import FeatureSource, PartStatus, find_inputs, run_batch
from ffc_cad.batch.backends import WORKER_DIED
from ffc_cad.batch.resume import done_report, job_key
from ffc_cad.cad.labels import read_face_labels
from ffc_cad.errors import ExitCode, InputError

REPO = Path(__file__).resolve().parents[1]
HOOKS = "batch_hooks"  # tests/batch_hooks.py, importable in spawned workers (sys.path is passed on)

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def library(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """4 generated parts with maps, a corrupt STEP, and what `ffc classify` says about each good part."""
    from ffc_cad.synth import generate_dataset

    root = tmp_path_factory.mktemp("batch")
    gen = root / "gen"
    generate_dataset(gen, count=4, seed=14)
    good = root / "good"
    good.mkdir()
    for p in sorted(gen.glob("part_*")):
        shutil.copy(p, good / p.name)
    (good / "corrupt.step").write_text("ISO-10303-21;\nHEADER;\nthis is not a STEP file\n")
    ref: dict[str, dict[str, str]] = {}
    for step in sorted(good.glob("part_*.step")):
        rep = root / "ref" / f"{step.stem}.report.json"
        rep.parent.mkdir(exist_ok=True)
        rc = cli.main(["classify", str(step), "--features", str(step.with_name(step.stem + ".features.json")),
                       "--report", str(rep), "--out", str(rep.with_suffix(".step")), "-q"])
        assert rc == 0
        ref[step.stem] = {f["id"]: f["label"] for f in json.loads(rep.read_text())["features"]}
    return {"root": root, "good": good, "ref": ref}


def _rows(out: Path) -> dict[str, dict]:
    rows = [json.loads(line) for line in (out / "summary.jsonl").read_text().splitlines()]
    return {Path(r["part"]).stem: r for r in rows}


def _check_labelled(out: Path, ref: dict[str, dict[str, str]], rows: dict[str, dict]) -> None:
    for name, labels in ref.items():
        assert rows[name]["labels"] == labels, name
        rep = json.loads((out / f"{name}.report.json").read_text())
        assert rep["format"] == "ffc-report/1" and {f["id"]: f["label"] for f in rep["features"]} == labels
        names = {a.name for a in read_face_labels(out / f"{name}.labeled.step").values()}
        assert names == {f"ffc:{lab}:{fid}" for fid, lab in labels.items()}


def test_local_batch_labels_as_classify_reports_bad_file_and_resumes(library, tmp_path, capsys) -> None:
    out = tmp_path / "out"
    rc = cli.main(["batch", str(library["good"]), "--out-dir", str(out), "--workers", "2"])
    assert rc == ExitCode.SOME_FEATURES_FAILED  # the corrupt part failed, the batch did not stop
    err = capsys.readouterr().err
    assert "ETA" in err and "error: " in err and "corrupt.step" in err
    rows = _rows(out)
    assert rows["corrupt"]["status"] == "failed" and "corrupt.step" in rows["corrupt"]["error"]
    assert all(rows[n]["status"] == "ok" and rows[n]["n_features"] == len(l) for n, l in library["ref"].items())
    _check_labelled(out, library["ref"], rows)
    with open(out / "summary.csv", newline="") as fh:
        table = list(csv.DictReader(fh))
    assert [Path(r["part"]).stem for r in table] == sorted(rows) and table[0]["status"] == "failed"
    assert not (out / ".summary.jsonl.partial").exists()
    before = {p: p.stat().st_mtime_ns for p in out.glob("part_*")}

    again = run_batch(library["good"], out, workers=2, progress=False)
    assert again.count(PartStatus.SKIPPED) == 4 and again.failed == 1 and again.n_features == 0
    assert {p: p.stat().st_mtime_ns for p in out.glob("part_*")} == before  # nothing rewritten
    _check_labelled(out, library["ref"], _rows(out))


def test_local_hung_and_crashing_parts_lose_only_themselves(library, tmp_path) -> None:
    src = tmp_path / "in"
    src.mkdir()
    for stem in ("part_0001", "part_0002"):
        for suffix in (".step", ".features.json"):
            shutil.copy(library["good"] / f"{stem}{suffix}", src / f"{stem}{suffix}")
    shutil.copy(library["good"] / "part_0003.step", src / "hang.step")
    shutil.copy(library["good"] / "part_0004.step", src / "crash.step")
    sys.path.insert(0, str(REPO / "tests"))
    from batch_hooks import misbehaving

    res = run_batch(src, tmp_path / "out", workers=2, timeout=90, progress=False, task=misbehaving)
    rows = {Path(r.part).stem: r for r in res.rows}
    assert "timed out after 90 s" in rows["hang"].error
    assert WORKER_DIED in rows["crash"].error
    assert rows["part_0001"].status is PartStatus.OK and rows["part_0002"].status is PartStatus.OK
    assert rows["part_0001"].labels == library["ref"]["part_0001"]
    assert rows["part_0002"].labels == library["ref"]["part_0002"]


def test_list_file_missing_map_and_name_clash(library, tmp_path) -> None:
    lst = tmp_path / "parts.txt"
    lst.write_text(f"# a list\n{library['good'] / 'missing.step'}\n\n{library['good'] / 'part_0001.step'}\n")
    inputs = find_inputs(lst, FeatureSource.MAPS)
    assert [i.name for i in inputs] == ["missing", "part_0001"] and inputs[1].map_path.is_file()
    assert find_inputs(lst, FeatureSource.AUTO)[1].map_path is None
    res = run_batch(lst, tmp_path / "out", workers=1, progress=False, features="maps")
    rows = {Path(r.part).stem: r for r in res.rows}
    assert rows["missing"].status is PartStatus.FAILED and "cannot read the part" in rows["missing"].error
    assert rows["part_0001"].labels == library["ref"]["part_0001"]
    (tmp_path / "b").mkdir()
    shutil.copy(library["good"] / "part_0001.step", tmp_path / "b" / "part_0001.step")
    lst.write_text(f"{library['good'] / 'part_0001.step'}\n{tmp_path / 'b' / 'part_0001.step'}\n")
    with pytest.raises(InputError, match="outputs would collide"):
        find_inputs(lst)


def test_resume_key_follows_input_model_and_settings(tmp_path) -> None:
    base = job_key("a", "m", "model", {"n_words": 10}, False)
    assert base == job_key("a", "m", "model", {"n_words": 10}, False)
    assert len({base, job_key("b", "m", "model", {"n_words": 10}, False),
                job_key("a", None, "model", {"n_words": 10}, False), job_key("a", "m", "other", {"n_words": 10}, False),
                job_key("a", "m", "model", {"n_words": 11}, False), job_key("a", "m", "model", {"n_words": 10}, True)}) == 6
    rep, step = tmp_path / "x.report.json", tmp_path / "x.labeled.step"
    rep.write_text(json.dumps({"batch": {"key": base}}))
    assert done_report(rep, base, [step]) is None  # its labeled STEP is missing
    step.write_text("x")
    assert done_report(rep, base, [step]) is not None and done_report(rep, "other", [step]) is None


# -- a real Dask cluster -----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed", reason="the ffc-cad[cluster] extra is not installed")
    env = {"PYTHONPATH": os.pathsep.join([str(REPO), str(REPO / "tests")])}
    import dask

    # ffc-cad meshes each feature in a child process it can kill: worker processes must not be daemonic
    with dask.config.set({"distributed.worker.daemon": False}), \
            distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                     dashboard_address=None, env=env) as lc:
        yield lc.scheduler_address


def test_dask_cluster_corrupt_and_hung_part_then_resume(library, cluster, tmp_path) -> None:
    src = tmp_path / "in"
    shutil.copytree(library["good"], src)
    shutil.copy(library["good"] / "part_0001.step", src / "hang.step")  # six parts: 4 good, corrupt, hung
    sys.path.insert(0, str(REPO / "tests"))
    from batch_hooks import misbehaving

    out = tmp_path / "out"
    res = run_batch(src, out, scheduler=cluster, timeout=90, progress=False, task=misbehaving)
    assert res.backend == "dask" and len(res.rows) == 6
    rows = _rows(out)
    assert rows["corrupt"]["status"] == "failed" and "not a readable STEP" in rows["corrupt"]["error"]
    assert rows["hang"]["status"] == "failed" and "timed out after 90 s" in rows["hang"]["error"]
    _check_labelled(out, library["ref"], rows)

    # second run, the real task: every done part is skipped; the stand-in hung part (a good part) now completes
    res = run_batch(src, out, scheduler=cluster, progress=False)
    rows = _rows(out)
    assert {n: r["status"] for n, r in rows.items()} == {
        **{n: "skipped" for n in library["ref"]}, "corrupt": "failed", "hang": "ok"}
    _check_labelled(out, library["ref"], rows)


def test_dask_batch_killed_midway_then_completed(library, cluster, tmp_path) -> None:
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "ffc_cad", "batch", str(library["good"]), "--out-dir", str(out), "-q"]
    env = dict(os.environ, PYTHONPATH=str(REPO), FFC_DASK_SCHEDULER=cluster)
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 400
    try:
        while not list(out.glob("part_*.report.json")):
            assert proc.poll() is None, proc.stderr.read().decode()
            assert time.monotonic() < deadline
            time.sleep(0.05)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    done_before = {p.name.split(".")[0] for p in out.glob("part_*.report.json")}
    assert 1 <= len(done_before) < 4 and not (out / "summary.jsonl").exists()

    rerun = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    assert rerun.returncode == ExitCode.SOME_FEATURES_FAILED, rerun.stderr
    rows = _rows(out)
    assert {n for n, r in rows.items() if r["status"] == "skipped"} == done_before
    assert {n for n, r in rows.items() if r["status"] == "ok"} == set(library["ref"]) - done_before
    _check_labelled(out, library["ref"], rows)


def test_describe_dataset_on_the_cluster_matches_local(library, cluster) -> None:
    import numpy as np

    from ffc_cad.params import Params
    from ffc_cad.pipeline import describe_dataset

    gen = library["root"] / "gen"  # labelled: PART.step + PART.features.json with labels
    local = describe_dataset(gen, Params(), workers=1)
    remote = describe_dataset(gen, Params(), scheduler=cluster)
    assert remote.ids == local.ids and remote.labels == local.labels and len(local.ids) >= 4
    for a, b in zip(local.descriptors, remote.descriptors):
        assert np.array_equal(a.pfh, b.pfh) and np.array_equal(a.th, b.th) and np.array_equal(a.shape, b.shape)


def test_bad_arguments_are_one_line_errors(library, tmp_path, capsys) -> None:
    assert cli.main(["batch", str(tmp_path / "none"), "--out-dir", str(tmp_path / "o")]) == ExitCode.BAD_INPUT
    assert capsys.readouterr().err.strip().count("\n") == 0
    (tmp_path / "file").write_text("x")
    rc = cli.main(["batch", str(library["good"]), "--out-dir", str(tmp_path / "file")])
    assert rc == ExitCode.BAD_INPUT and "not a folder" in capsys.readouterr().err
    rc = cli.main(["batch", str(library["good"]), "--out-dir", str(tmp_path / "o"), "--model", str(tmp_path / "file")])
    assert rc == ExitCode.BAD_INPUT and "model" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()  # nothing written before the arguments are checked
    from ffc_cad.batch.task import mesh_available

    if not mesh_available():
        rc = cli.main(["batch", str(library["good"]), "--out-dir", str(tmp_path / "o"), "--mesh"])
        assert rc == ExitCode.BAD_INPUT and "ffc mesh" in capsys.readouterr().err
