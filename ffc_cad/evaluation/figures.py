"""The README's tables, rendered from the committed artefacts that ``make figures`` writes.

``make figures`` (``benchmarks/figures.py``) measures and writes ``docs/evaluation/figures.json`` and
``docs/benchmarks/pipeline.json``; :func:`render_tables` turns them into the Markdown tables, and
:func:`splice_readme` puts each table between its markers in README.md
(``<!-- figures:NAME -->`` ... ``<!-- /figures:NAME -->``). A test renders the committed JSON again
and checks that the README holds exactly those tables, so no figure in the README is typed in.
"""

from __future__ import annotations

import re
from typing import Any

from ffc_cad.evaluation.paper import PAPER_TABLE2, PAPER_TABLE3
from ffc_cad.evaluation.report_md import fmt

__all__ = ["TABLES", "render_tables", "splice_readme", "readme_blocks"]

#: the README tables, in README order
TABLES: tuple[str, ...] = ("evaluation", "generalisation", "benchmark")
_CLASSES = ("boss", "rib", "other")


def _recall(rec: dict[str, Any]) -> str:
    return " / ".join(fmt(rec.get(c), 2) for c in _CLASSES if c in rec)


def _cv_cell(row: dict[str, Any] | None) -> str:
    if row is None:
        return "–"
    return f"{fmt(row['accuracy_mean'])} ± {fmt(row['accuracy_std'])} ({_recall(row['recall'])})"


def _evaluation(fig: dict[str, Any]) -> str:
    seeds = fig["cv"]["seeds"]
    head = ["vector and classifier", "paper"] + [f"ours, set seed {s}" for s in seeds]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in fig["cv"]["rows"]:
        paper = PAPER_TABLE2.get(row["paper"]) if row.get("paper") else None
        cells = [row["label"], fmt(paper["accuracy"], 2) if paper else "–"]
        cells += [_cv_cell(row["by_seed"].get(str(s))) for s in seeds]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _holdout_cell(r: dict[str, Any] | None) -> str:
    if r is None:
        return "–"
    return f"{fmt(r['accuracy'])} ({_recall(r['recall'])})"


def _generalisation(fig: dict[str, Any]) -> str:
    g = fig["generalisation"]
    head = ["test set", "features", f"paper's vector, K_N {g['paper_k']}", "shipped recipe"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for s in g["sets"]:
        lines.append(f"| {s['label']} | {s['n_features']} | {_holdout_cell(s.get('paper'))} | "
                     f"{_holdout_cell(s.get('shipped'))} |")
    return "\n".join(lines)


_BENCH_ROWS = (("read STEP", "read STEP (OCP)", None), ("tessellate", "dense tessellation (gmsh)", None),
               ("keypoints", "key point sampling (k-means++ / k-means)", "keypoint_sampling"),
               ("pfh", "PFH calculation", "pfh"), ("th", "TH calculation", "th"),
               ("shape", "orientation and proportions (ours)", None), ("casting", "casting-engineer block (ours)", None),
               ("bof", "BoF feature vector", "bof_vector"),
               ("classify", "class identification (shipped learner; paper: k-NN)", "class_identification"))


def _seconds(x: float | None) -> str:
    return "–" if x is None else f"{x:.3f} s"


def _benchmark(bench: dict[str, Any]) -> str:
    paper = PAPER_TABLE3["identification"]
    lines = ["| stage (identification, one feature) | ffc-cad | paper (Core i9) |", "|---|---|---|"]
    med = bench["median_s"]
    for key, label, pkey in _BENCH_ROWS:
        if key in med:
            lines.append(f"| {label} | {_seconds(med[key])} | {_seconds(paper.get(pkey)) if pkey else '–'} |")
    lines.append(f"| **identification (all the stages above but reading and tessellation)** | "
                 f"**{_seconds(bench['identification_median_s'])}** | **{_seconds(paper['total'])}** |")
    lines.append(f"| STEP-to-labels, including tessellation and the labeled STEP | "
                 f"{_seconds(bench['step_to_labels_median_s'])} | – |")
    if "model_load_s" in bench:
        lines.append(f"| model load, once per process (not in the rows above) | {_seconds(bench['model_load_s'])} | – |")
    return "\n".join(lines)


def render_tables(figures: dict[str, Any], bench: dict[str, Any]) -> dict[str, str]:
    """The README's tables.

    Args:
        figures: the content of ``docs/evaluation/figures.json``.
        bench: the content of ``docs/benchmarks/pipeline.json``.

    Returns:
        table name (:data:`TABLES`) -> Markdown table (no trailing newline).
    """
    return {"evaluation": _evaluation(figures), "generalisation": _generalisation(figures),
            "benchmark": _benchmark(bench)}


def _pattern(name: str) -> re.Pattern[str]:
    return re.compile(rf"(<!-- figures:{name} -->\n)((?:.*?\n)?)(<!-- /figures:{name} -->)", re.S)


def readme_blocks(readme: str) -> dict[str, str]:
    """The text between each table's markers in ``readme`` (absent tables are left out)."""
    out = {}
    for name in TABLES:
        m = _pattern(name).search(readme)
        if m:
            out[name] = m.group(2).removesuffix("\n")
    return out


def splice_readme(readme: str, tables: dict[str, str]) -> str:
    """``readme`` with each table put between its markers.

    Raises:
        ValueError: a table's markers are missing.
    """
    for name, table in tables.items():
        pat = _pattern(name)
        if not pat.search(readme):
            raise ValueError(f"README has no <!-- figures:{name} --> markers")
        readme = pat.sub(lambda m: m.group(1) + table + "\n" + m.group(3), readme, count=1)
    return readme
