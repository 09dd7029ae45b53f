"""The third independent hold-out set (benchmarks/holdout3): committed maps are well-formed and consistent
with their STEP files, the classes are balanced, and the generator reproduces a committed part."""

from __future__ import annotations

import collections
import importlib.util
import json
import sys
from pathlib import Path

import pytest

from ffc_cad.cad.reader import load_part
from ffc_cad.featuremap import load_feature_map

ROOT = Path(__file__).resolve().parents[1] / "benchmarks" / "holdout3"
PARTS = ROOT / "parts"
MAPS = sorted(PARTS.glob("h3_*.features.json"))
LABELS = {"boss", "rib", "other"}


def test_forty_parts_each_with_its_step():
    assert len(MAPS) == 40
    for m in MAPS:
        assert (PARTS / json.loads(m.read_text())["part"]).is_file(), m.name


@pytest.mark.parametrize("path", MAPS, ids=lambda p: p.name.split(".")[0])
def test_map_is_consistent_with_its_step(path):
    fmap = load_feature_map(path)  # validates format, ids, no face twice within or across features
    part = load_part(fmap.part_path())
    assert part.n_solids == 1
    fmap.validate_faces(part.n_faces)  # every named face exists in the STEP
    used = [n for f in fmap.features for n in f.faces]
    assert len(used) == len(set(used))
    assert len(used) < part.n_faces  # the base keeps faces of its own
    raw = json.loads(path.read_text())["features"]
    for f, r in zip(fmap.features, raw):
        assert f.label in LABELS
        assert r["kind"].startswith(f.label + "_"), (f.id, r["kind"])
        assert r["dims_mm"] and all(isinstance(v, (int, float, str)) for v in r["dims_mm"].values())
        assert len(f.faces) >= 3, f.id


def test_classes_are_balanced():
    counts = collections.Counter(f.label for m in MAPS for f in load_feature_map(m).features)
    assert set(counts) == LABELS
    assert min(counts.values()) >= 30, counts
    assert 150 <= sum(counts.values()) <= 210, counts


def test_generator_reproduces_a_committed_part(tmp_path):
    spec = importlib.util.spec_from_file_location("h3gen", ROOT / "generate.py")
    gen = importlib.util.module_from_spec(spec)
    sys.modules["h3gen"] = gen  # dataclasses look their module up
    spec.loader.exec_module(gen)
    wants = gen.plan(40, 3)
    gen.make_part(3, 1, wants[1], tmp_path, "h3_001")
    for suffix in (".step", ".features.json"):
        assert (tmp_path / f"h3_001{suffix}").read_bytes() == (PARTS / f"h3_001{suffix}").read_bytes(), suffix
