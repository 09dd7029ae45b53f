"""PNG figures of the report (matplotlib, Agg backend, imported lazily)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ffc_cad.extras import Extra, require

__all__ = ["plot_confusions", "plot_sweep", "plot_visual_words"]


def _plt() -> Any:
    matplotlib = require("matplotlib", Extra.PLOTS, "the evaluation figures")

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def plot_confusions(matrices: dict[str, np.ndarray], classes: Sequence[str], path: Path,
                    accuracies: dict[str, float] | None = None) -> Path:
    """Side-by-side confusion matrices (rows true, columns predicted), Table 2 as a picture.

    Args:
        matrices: title -> (c, c) matrix.
        classes: class order.
        path: PNG to write.
        accuracies: optional title -> accuracy shown in each title.

    Returns:
        ``path``.
    """
    plt = _plt()
    n = len(matrices)
    fig, axes = plt.subplots(1, n, figsize=(3.6 * n, 3.4), squeeze=False)
    for ax, (title, m) in zip(axes[0], matrices.items()):
        m = np.asarray(m)
        rows = m.sum(axis=1, keepdims=True)
        frac = np.divide(m, rows, out=np.zeros(m.shape, float), where=rows > 0)
        ax.imshow(frac, cmap="Blues", vmin=0, vmax=1)
        for i in range(m.shape[0]):
            for j in range(m.shape[1]):
                ax.text(j, i, str(int(m[i, j])), ha="center", va="center",
                        color="white" if frac[i, j] > 0.6 else "black")
        ax.set_xticks(range(len(classes)), classes)
        ax.set_yticks(range(len(classes)), classes)
        ax.set_xlabel("predicted")
        ax.set_ylabel("true")
        acc = f" (acc {accuracies[title]:.3f})" if accuracies and title in accuracies else ""
        ax.set_title(f"{title}{acc}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_sweep(accuracy: np.ndarray, n_words: Sequence[int], columns: Sequence[str], path: Path,
               title: str = "") -> Path:
    """Figure 10 as a heat map with the accuracy written in each cell.

    Args:
        accuracy: (rows, cols).
        n_words: row labels.
        columns: column labels.
        path: PNG to write.
        title: figure title.

    Returns:
        ``path``.
    """
    plt = _plt()
    a = np.asarray(accuracy)
    fig, ax = plt.subplots(figsize=(max(7.0, 1.5 + 0.75 * a.shape[1]), max(3.5, 1.2 + 0.38 * a.shape[0])))
    im = ax.imshow(a, cmap="viridis", vmin=min(0.4, float(np.nanmin(a))), vmax=1.0, aspect="auto")
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            ax.text(j, i, f"{a[i, j]:.2f}", ha="center", va="center", fontsize=7,
                    color="black" if a[i, j] > 0.75 else "white")
    ax.set_yticks(range(len(n_words)), [str(w) for w in n_words])
    ax.set_xticks(range(len(columns)), list(columns), fontsize=7)
    ax.set_ylabel("N_w (visual words)")
    ax.set_xlabel("key point density (relative to the densest; vertices per key point)")
    ax.set_title(title, fontsize=9)
    fig.colorbar(im, ax=ax, label="accuracy")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_visual_words(points: Sequence[np.ndarray], words: Sequence[np.ndarray], titles: Sequence[str],
                      n_words: int, path: Path) -> Path:
    """Figure 6: key points of a few features, coloured by the visual word of their PFH.

    Args:
        points: (k_i, 3) key point positions per feature.
        words: (k_i,) word index per key point.
        titles: one title per feature.
        n_words: N_w (fixes the colour of each word across panels).
        path: PNG to write.

    Returns:
        ``path``.
    """
    plt = _plt()
    n = max(len(points), 1)
    fig = plt.figure(figsize=(3.4 * n, 3.6))
    cmap = plt.get_cmap("tab10" if n_words <= 10 else "tab20", max(n_words, 1))
    for i, (p, w, t) in enumerate(zip(points, words, titles)):
        ax = fig.add_subplot(1, n, i + 1, projection="3d")
        p = np.asarray(p)
        if len(p):
            ax.scatter(p[:, 0], p[:, 1], p[:, 2], c=np.asarray(w), cmap=cmap, vmin=-0.5, vmax=n_words - 0.5, s=9,
                       depthshade=False)
            span = (p.max(axis=0) - p.min(axis=0)).max() / 2 or 1.0
            mid = (p.max(axis=0) + p.min(axis=0)) / 2
            ax.set_xlim(mid[0] - span, mid[0] + span)
            ax.set_ylim(mid[1] - span, mid[1] + span)
            ax.set_zlim(mid[2] - span, mid[2] + span)
        ax.set_title(t, fontsize=8)
        ax.tick_params(labelsize=6)
    fig.suptitle(f"key points coloured by visual word (N_w = {n_words})", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
