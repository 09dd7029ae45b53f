"""The paper's published numbers (section 4), for side-by-side comparison in the report."""

from __future__ import annotations

from typing import Any

__all__ = ["PAPER_CLASSES", "PAPER_TABLE2", "PAPER_TABLE3", "PAPER_FIGURE10_ROW_MEAN"]

PAPER_CLASSES: tuple[str, ...] = ("boss", "rib", "other")

#: Table 2: pooled 10-fold confusion matrices (rows true, columns predicted), 75 boss / 87 rib / 23 other.
PAPER_TABLE2: dict[str, dict[str, Any]] = {
    "bof": {"confusion": [[70, 5, 0], [2, 83, 2], [4, 6, 13]], "recall": [0.93, 0.95, 0.57], "accuracy": 0.89},
    "th": {"confusion": [[61, 11, 3], [4, 83, 0], [6, 4, 13]], "recall": [0.81, 0.95, 0.57], "accuracy": 0.84},
    "combined": {"confusion": [[71, 4, 0], [1, 85, 1], [4, 4, 15]], "recall": [0.95, 0.98, 0.65], "accuracy": 0.92},
}

#: Table 3 (Core i9-9700), seconds.
PAPER_TABLE3: dict[str, dict[str, float]] = {
    "learning": {"keypoint_sampling": 10.0, "pfh": 20.0, "th": 1.0, "codebook_construction": 20.0, "bof_vector": 0.1},
    "identification": {"keypoint_sampling": 10.0, "pfh": 20.0, "th": 1.0, "bof_vector": 0.1,
                       "class_identification": 0.05, "total": 31.0},
}

#: Figure 10: mean accuracy over the ten densities per N_w = 2..15 (BoF vector only).
PAPER_FIGURE10_ROW_MEAN: dict[int, float] = {
    2: 0.50, 3: 0.66, 4: 0.71, 5: 0.76, 6: 0.80, 7: 0.81, 8: 0.82, 9: 0.85, 10: 0.86, 11: 0.87, 12: 0.88,
    13: 0.88, 14: 0.89, 15: 0.88,
}
