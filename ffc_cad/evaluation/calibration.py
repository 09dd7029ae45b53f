"""Calibration of the classifier's confidence: does a vote fraction of 0.8 mean 80 % right?

``reliability`` bins features by confidence and compares each bin's mean confidence with its accuracy;
``expected_calibration_error`` is the count-weighted mean gap (ECE). ``abstain_rate`` is the share of
features below an abstain threshold and the accuracy of those kept. ``fit_temperature`` finds the
temperature (``Params.vote_temperature``) that makes out-of-fold class probabilities most likely.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

__all__ = ["ReliabilityBin", "reliability", "expected_calibration_error", "abstain_summary", "plot_reliability",
           "calibration_block", "calibration_md", "fit_temperature"]


@dataclass(frozen=True)
class ReliabilityBin:
    """Features whose confidence is in ``[lo, hi)`` (the last bin includes 1)."""

    lo: float
    hi: float
    count: int
    mean_confidence: float
    accuracy: float


def _arrays(confidence: Sequence[float], correct: Sequence[bool]) -> tuple[np.ndarray, np.ndarray]:
    conf = np.asarray(confidence, float).ravel()
    ok = np.asarray(correct, bool).ravel()
    if conf.shape != ok.shape:
        raise ValueError(f"confidence ({conf.shape[0]}) and correct ({ok.shape[0]}) differ in length")
    if conf.size and (conf.min() < 0 or conf.max() > 1):
        raise ValueError("confidence must lie in [0, 1]")
    return conf, ok


def reliability(confidence: Sequence[float], correct: Sequence[bool], n_bins: int = 10) -> list[ReliabilityBin]:
    """Equal-width confidence bins (empty bins left out).

    Args:
        confidence: (n,) float in [0, 1], the vote fraction of each predicted label.
        correct: (n,) bool, whether the prediction was right.
        n_bins: number of bins over [0, 1].

    Returns:
        The non-empty bins, lowest first.
    """
    conf, ok = _arrays(confidence, correct)
    edges = np.linspace(0.0, 1.0, n_bins + 1)
    # floor with a little slack: 0.6 with 5 bins belongs to [0.6, 0.8) despite 0.6000000000000001 edges
    idx = np.clip(np.floor(conf * n_bins + 1e-9).astype(int), 0, n_bins - 1)
    out = []
    for b in range(n_bins):
        m = idx == b
        if m.any():
            out.append(ReliabilityBin(float(edges[b]), float(edges[b + 1]), int(m.sum()), float(conf[m].mean()),
                                      float(ok[m].mean())))
    return out


def expected_calibration_error(confidence: Sequence[float], correct: Sequence[bool], n_bins: int = 10) -> float:
    """Count-weighted mean |accuracy - mean confidence| over the bins (0 = perfectly calibrated)."""
    bins = reliability(confidence, correct, n_bins)
    n = sum(b.count for b in bins)
    return float(sum(b.count * abs(b.accuracy - b.mean_confidence) for b in bins) / n) if n else 0.0


def abstain_summary(confidence: Sequence[float], correct: Sequence[bool], below: float) -> dict[str, float]:
    """Share of features marked uncertain (confidence < ``below``) and the accuracy of the rest and of them."""
    conf, ok = _arrays(confidence, correct)
    unsure = conf < below
    kept = ~unsure
    return {"threshold": float(below), "abstain_rate": float(unsure.mean()) if conf.size else 0.0,
            "accuracy_kept": float(ok[kept].mean()) if kept.any() else float("nan"),
            "accuracy_uncertain": float(ok[unsure].mean()) if unsure.any() else float("nan")}


def plot_reliability(bins: list[ReliabilityBin], out: str | Path, title: str = "") -> Path:
    """Reliability diagram (accuracy against mean confidence per bin, bar width = bin) as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4.2, 4.2), dpi=120)
    ax.plot([0, 1], [0, 1], "k--", lw=0.8, label="calibrated")
    ax.bar([b.lo for b in bins], [b.accuracy for b in bins], width=[b.hi - b.lo for b in bins], align="edge",
           alpha=0.5, edgecolor="k", label="accuracy")
    ax.plot([b.mean_confidence for b in bins], [b.accuracy for b in bins], "o-", color="C3", label="per bin")
    for b in bins:
        ax.annotate(str(b.count), (b.lo + 0.5 * (b.hi - b.lo), b.accuracy), ha="center", va="bottom", fontsize=7)
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.05)
    ax.set_xlabel("confidence (vote fraction)")
    ax.set_ylabel("accuracy")
    ax.set_title(title, fontsize=9)
    ax.legend(loc="upper left", fontsize=7)
    fig.tight_layout()
    out = Path(out)
    fig.savefig(out)
    plt.close(fig)
    return out


def calibration_block(confidence: Sequence[float], correct: Sequence[bool], below: float, n_bins: int = 5
                      ) -> dict[str, object]:
    """JSON-ready calibration of out-of-fold predictions: reliability bins, ECE and the abstain rate."""
    bins = reliability(confidence, correct, n_bins)
    return {"n_bins": n_bins, "ece": expected_calibration_error(confidence, correct, n_bins),
            "bins": [b.__dict__ for b in bins], "abstain": abstain_summary(confidence, correct, below)}


def calibration_md(block: dict[str, object], title: str) -> list[str]:
    """Markdown lines: a text reliability diagram (one row per bin), the ECE and the abstain rate."""
    ab = block["abstain"]  # type: ignore[index]
    lines = [f"### {title}", "", "| confidence | features | mean confidence | accuracy | |", "|---|---|---|---|---|"]
    for b in block["bins"]:  # type: ignore[union-attr]
        bar = "#" * int(round(20 * b["accuracy"]))
        lines.append(f"| {b['lo']:.1f}-{b['hi']:.1f} | {b['count']} | {b['mean_confidence']:.3f} | {b['accuracy']:.3f} | `{bar}` |")
    lines += ["", f"Expected calibration error (ECE, {block['n_bins']} bins): {block['ece']:.3f}. "
              f"Abstain threshold {ab['threshold']:.2f}: {100 * ab['abstain_rate']:.1f} % of features marked "
              f"`uncertain`; accuracy of the others {_num(ab['accuracy_kept'])}, of the uncertain "
              f"{_num(ab['accuracy_uncertain'])}.", ""]
    return lines


def _num(x: float | None) -> str:
    """A 3-decimal figure, or "–" where there is nothing to measure (e.g. no uncertain feature)."""
    return "–" if x is None else f"{x:.3f}"


def fit_temperature(votes: np.ndarray, true_index: Sequence[int], bounds: tuple[float, float] = (0.05, 20.0)) -> float:
    """The temperature T minimising the negative log-likelihood of the true classes under p^(1/T).

    Args:
        votes: (n, C) float out-of-fold class probabilities (rows sum to 1).
        true_index: (n,) int column of each feature's true class.
        bounds: the range searched for T.

    Returns:
        T (1 when ``votes`` is empty). The label (a row's argmax) does not depend on it.
    """
    from scipy.optimize import minimize_scalar

    from ffc_cad.learning.learners import temper

    votes = np.asarray(votes, float)
    idx = np.asarray(true_index, np.int64)
    if votes.ndim != 2 or idx.shape != (len(votes),):
        raise ValueError("votes must be (n, C) and true_index (n,)")
    if not len(votes):
        return 1.0
    rows = np.arange(len(votes))

    def nll(log_t: float) -> float:
        p = temper(votes, float(np.exp(log_t)))[rows, idx]
        return float(-np.log(np.clip(p, 1e-12, None)).mean())

    res = minimize_scalar(nll, bounds=(np.log(bounds[0]), np.log(bounds[1])), method="bounded",
                          options={"xatol": 1e-4})
    return float(np.exp(res.x))
