"""benchmarks/real_neighbours.py: the kinds of a real feature's nearest training features."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import real_neighbours  # noqa: E402

from ffc_cad.api import default_model_path, load_model  # noqa: E402


def _manifest(tmp_path: Path, records: list[dict]) -> Path:
    p = tmp_path / "manifest.json"
    p.write_text(json.dumps({"records": records}))
    return p


def test_majority_names_the_most_common_label_and_none_on_a_tie():
    assert real_neighbours.neighbour_majority(["boss", "rib", "boss", "other", "boss"]) == "boss"
    assert real_neighbours.neighbour_majority(["rib", "rib", "boss", "boss", "other"]) is None
    assert real_neighbours.neighbour_majority(["other"]) == "other"
    assert real_neighbours.neighbour_majority([]) is None


def test_kinds_are_read_per_part_and_feature(tmp_path):
    m = _manifest(tmp_path, [{"step": "part_0001.step", "kinds": {"boss-1": "boss-post", "rib-1": "rib-arc"}},
                             {"step": "part_0002.step", "kinds": {"boss-1": "boss-round"}}])
    kinds = real_neighbours.training_kinds(m, ["part_0001.step#boss-1", "part_0002.step#boss-1"])
    assert kinds["part_0001.step#boss-1"] == "boss-post"
    assert kinds["part_0002.step#boss-1"] == "boss-round"
    assert kinds["part_0001.step#rib-1"] == "rib-arc"


def test_a_manifest_of_another_training_set_is_refused(tmp_path):
    """The bundled model's 720 training features are not in a one-part manifest."""
    clf = load_model(default_model_path())
    m = _manifest(tmp_path, [{"step": "part_0001.step", "kinds": {"boss-1": "boss-post"}}])
    with pytest.raises(ValueError, match="not the model's training set"):
        real_neighbours.training_kinds(m, list(clf.feature_ids_))


def test_a_missing_manifest_is_a_one_line_error(tmp_path, capsys):
    out = tmp_path / "out"
    assert real_neighbours.main(["--train", str(tmp_path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "manifest.json" in err[0]
    assert not out.exists()
