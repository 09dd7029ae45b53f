"""Bad input found by the review of issue 8: each exits 2 with one ``error:`` line, no traceback and no
output left behind. Real subprocesses of the ``ffc`` command."""

from __future__ import annotations

import json
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

FFC = [sys.executable, "-m", "ffc_cad"]
SAMPLES = Path(__file__).resolve().parents[1] / "samples"
PART, MAP = SAMPLES / "bracket.step", SAMPLES / "bracket.features.json"


def run(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([*FFC, *args], capture_output=True, text=True, timeout=timeout)


def assert_exit_2(res: subprocess.CompletedProcess, needle: str) -> None:
    assert res.returncode == 2, (res.returncode, res.stdout, res.stderr)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    assert "Traceback" not in res.stderr and needle in lines[0], lines[0]


@pytest.mark.parametrize("args, needle", [
    (["--n-words", "0"], "n_words must be at least 1"),
    (["-k", "0"], "k_neighbors must be at least 1"),
    (["--th-max-mm", "nan"], "th_max_mm"),
    (["--th-weight", "-1"], "th_weight"),
    (["--workers", "0"], "--workers"),
])
def test_bad_train_option_fails_before_any_work(tmp_path: Path, args: list[str], needle: str) -> None:
    res = run("train", str(SAMPLES), "--out", str(tmp_path / "m.npz"), *args, timeout=60)
    assert_exit_2(res, needle)
    assert list(tmp_path.iterdir()) == []


def test_bad_evaluate_option(tmp_path: Path) -> None:
    assert_exit_2(run("evaluate", str(SAMPLES), "-k", "0", "--report-dir", str(tmp_path / "r"), timeout=60),
                  "k_neighbors")
    assert_exit_2(run("evaluate", str(SAMPLES), "--paper", "-k", "5", "--report-dir", str(tmp_path / "r"),
                      timeout=60), "--paper")
    assert not (tmp_path / "r").exists()


def _bundled_with(tmp_path: Path, **params: object) -> Path:
    from ffc_cad.api import default_model_path

    out = tmp_path / "bad-model.npz"
    with zipfile.ZipFile(default_model_path()) as src, zipfile.ZipFile(out, "w") as dst:
        for name in src.namelist():
            data = src.read(name)
            if name == "model.json":
                meta = json.loads(data)
                meta["params"].update(params)
                data = json.dumps(meta).encode()
            dst.writestr(name, data)
    return out


@pytest.mark.parametrize("params, needle", [({"th_sign": "bogus"}, "th_sign must be one of"),
                                            ({"k_neighbors": -2}, "k_neighbors"),
                                            ({"th_bins": 40}, "columns")])
def test_invalid_model_file(tmp_path: Path, params: dict, needle: str) -> None:
    model = _bundled_with(tmp_path, **params)
    res = run("classify", str(PART), "--features", str(MAP), "--model", str(model),
              "--report", str(tmp_path / "r.json"))
    assert_exit_2(res, needle)
    assert str(model) in res.stderr and not (tmp_path / "r.json").exists()
    assert_exit_2(run("model", str(model), timeout=60), needle)


def test_unwritable_out_under_proc(tmp_path: Path) -> None:
    res = run("classify", str(PART), "--features", str(MAP), "--out", "/proc/ffc-labeled.step",
              "--report", str(tmp_path / "r.json"), timeout=60)
    assert_exit_2(res, "/proc/ffc-labeled.step")
    assert not (tmp_path / "r.json").exists()
    assert_exit_2(run("extract", str(PART), "--out", "/proc/ffc.features.json", timeout=60), "/proc")


def test_deeply_nested_feature_map(tmp_path: Path) -> None:
    deep = tmp_path / "deep.features.json"
    deep.write_text("[" * 200_000 + "]" * 200_000)
    res = run("classify", str(PART), "--features", str(deep), "--report", str(tmp_path / "r.json"), timeout=60)
    assert_exit_2(res, "nested too deeply")
    assert not (tmp_path / "r.json").exists()


def test_label_and_train_refuse_stdout(tmp_path: Path) -> None:
    assert_exit_2(run("label", str(PART), "--features", str(MAP), "--out", "-", timeout=60), "--out -")
    assert_exit_2(run("train", str(SAMPLES), "--out", "-", timeout=60), "--out -")


def test_synth_refuses_a_non_empty_folder_and_overwrite_replaces_its_own(tmp_path: Path) -> None:
    out = tmp_path / "set"
    first = run("synth", str(out), "--count", "2", "--seed", "3", "--families", "plate")
    assert first.returncode == 0, first.stderr
    before = sorted(p.name for p in out.iterdir())
    assert "part_0002.step" in before
    again = run("synth", str(out), "--count", "1", "--seed", "4", "--families", "plate", timeout=60)
    assert_exit_2(again, "not empty")
    assert sorted(p.name for p in out.iterdir()) == before
    res = run("synth", str(out), "--count", "1", "--seed", "4", "--families", "plate", "--overwrite")
    assert res.returncode == 0, res.stderr
    assert sorted(p.name for p in out.iterdir()) == ["manifest.json", "part_0001.features.json", "part_0001.step"]
    assert json.loads((out / "manifest.json").read_text())["seed"] == 4
    # a file that ffc synth did not write is never deleted, even with --overwrite
    (out / "mine.txt").write_text("keep")
    refused = run("synth", str(out), "--count", "1", "--seed", "5", "--families", "plate", "--overwrite", timeout=60)
    assert_exit_2(refused, "mine.txt")
    assert (out / "mine.txt").read_text() == "keep" and (out / "part_0001.step").is_file()
