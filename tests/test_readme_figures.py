"""Every table of figures in the README is the one rendered from the committed artefacts of `make figures`."""

from __future__ import annotations

import json
from pathlib import Path

from ffc_cad.evaluation.figures import TABLES, readme_blocks, render_tables, splice_readme

ROOT = Path(__file__).resolve().parents[1]


def _artefacts() -> tuple[dict, dict]:
    figures = json.loads((ROOT / "docs" / "evaluation" / "figures.json").read_text())
    bench = json.loads((ROOT / "docs" / "benchmarks" / "pipeline.json").read_text())
    return figures, bench


def test_readme_tables_are_the_committed_artefacts() -> None:
    figures, bench = _artefacts()
    readme = (ROOT / "README.md").read_text()
    blocks = readme_blocks(readme)
    assert set(blocks) == set(TABLES), "every figure table of the README sits between its markers"
    assert blocks == render_tables(figures, bench)
    assert "make figures" in readme and "docs/evaluation/figures.json" in readme
    assert "docs/benchmarks/pipeline.json" in readme


def test_artefacts_hold_what_the_tables_say() -> None:
    """The figures file points at the reports it was taken from, and they agree with it."""
    figures, _ = _artefacts()
    shipped = next(r for r in figures["cv"]["rows"] if r["paper"] is None)
    for seed, rep in figures["cv"]["reports"].items():
        full = json.loads((ROOT / rep["shipped"]).read_text())
        assert full["shipped"]["accuracy_mean"] == shipped["by_seed"][seed]["accuracy_mean"]
        # the shipped row is the row of the shipped vector and learner on the same folds (one vector builder);
        # reports of schema-2 models name no learner or casting block: the k-NN on [BoF | TH | shape]
        p = {"casting_weight": 0.0, "classifier": "knn", **full["params"]}
        kind = "combined+shape+casting" if p["casting_weight"] else "combined+shape"
        row = next(r for r in full["comparison"] if r["name"] == f"{kind}/{p['classifier']}")
        assert row["confusion"] == full["shipped"]["confusion"]
        assert full["params"] == figures["model"]["params"]
        paper = json.loads((ROOT / rep["paper"]).read_text())
        assert paper["params"]["k_neighbors"] == 3 and paper["params"]["shape_weight"] == 0
    for s in figures["generalisation"]["sets"]:
        for recipe in ("shipped", "paper"):
            held = json.loads((ROOT / s[recipe]["report"]).read_text())
            assert held["accuracy"] == s[recipe]["accuracy"] and held["n_features"] == s["n_features"]


def test_splice_replaces_only_between_markers() -> None:
    text = "a\n<!-- figures:evaluation -->\nold\n<!-- /figures:evaluation -->\nb\n"
    assert splice_readme(text, {"evaluation": "| new |"}) == (
        "a\n<!-- figures:evaluation -->\n| new |\n<!-- /figures:evaluation -->\nb\n")
