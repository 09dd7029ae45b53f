"""The smaller ``ffc`` commands through real subprocesses: label, faces, synth arguments, help."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from ffc_cad.cad.labels import read_face_labels
from ffc_cad.cad.reader import face_table, load_part
from ffc_cad.featuremap import load_feature_map

SAMPLES = Path(__file__).resolve().parents[1] / "samples"


def ffc(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ffc_cad", *args], capture_output=True, text=True, timeout=600)


def test_label_writes_the_maps_own_labels(tmp_path):
    out = tmp_path / "truth.step"
    res = ffc("label", str(SAMPLES / "lever.step"), "--features", str(SAMPLES / "lever.features.json"), "--out", str(out))
    assert res.returncode == 0, res.stderr
    fmap = load_feature_map(SAMPLES / "lever.features.json")
    attrs = read_face_labels(out)
    want = {n: f"ffc:{f.label}:{f.id}" for f in fmap.features for n in f.faces}
    assert {n: a.name for n, a in attrs.items()} == want


def test_faces_json_matches_the_reader():
    res = ffc("faces", str(SAMPLES / "housing.step"), "--json")
    assert res.returncode == 0, res.stderr
    rows = json.loads(res.stdout)  # stdout is pure JSON: OCCT's chatter is silenced
    assert rows == json.loads(json.dumps(face_table(load_part(SAMPLES / "housing.step"))))
    assert [r["name"] for r in rows] == [f"Face{i}" for i in range(1, len(rows) + 1)]


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--count", "0"], "count"),
        (["--count", "-3"], "count"),
        (["--families", "nonsense"], "nonsense"),
    ],
)
def test_synth_bad_arguments(tmp_path, args, needle):
    res = ffc("synth", str(tmp_path / "out"), *args)
    assert res.returncode == 2
    assert res.stderr.startswith("error: ") and needle in res.stderr and "Traceback" not in res.stderr


def test_synth_unwritable_folder(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    res = ffc("synth", str(blocker / "sub"), "--count", "1")
    assert res.returncode == 2 and res.stderr.startswith("error: ") and str(blocker) in res.stderr


def test_every_command_has_help():
    for cmd in ("classify", "train", "synth", "evaluate", "extract", "label", "faces", "model"):
        res = ffc(cmd, "--help")
        assert res.returncode == 0 and "usage: ffc " + cmd in res.stdout


def test_usage_error_exit_code():
    res = ffc("classify")
    assert res.returncode == 2 and "usage:" in res.stderr
