"""Cross-validated evaluation of the classifier: the paper's Tables 2-3 and Figure 10, and comparisons.

Entry point: :func:`run_evaluation` (``ffc evaluate``). Lower level: :func:`evaluate_data` on
descriptors already computed, :func:`make_folds`, :func:`cross_validate`, :func:`run_sweep`.
"""

from __future__ import annotations

from ffc_cad.evaluation.crossval import Config, CVOutput, cross_validate
from ffc_cad.evaluation.data import EvalData, from_descriptors
from ffc_cad.evaluation.folds import Fold, check_class_counts, class_order, make_folds
from ffc_cad.evaluation.metrics import ClassificationResult, confusion, recall_precision
from ffc_cad.evaluation.runner import evaluate_data, run_evaluation
from ffc_cad.evaluation.sweep import SweepResult, paper_densities, run_sweep

__all__ = [
    "run_evaluation",
    "evaluate_data",
    "EvalData",
    "from_descriptors",
    "Fold",
    "make_folds",
    "check_class_counts",
    "class_order",
    "Config",
    "CVOutput",
    "cross_validate",
    "ClassificationResult",
    "confusion",
    "recall_precision",
    "SweepResult",
    "run_sweep",
    "paper_densities",
]
