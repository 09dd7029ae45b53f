"""Table-3-style processing times of the learning and identification phases."""

from __future__ import annotations

from typing import Any

import numpy as np

from ffc_cad.evaluation.crossval import CVOutput
from ffc_cad.evaluation.data import EvalData

__all__ = ["timing_table"]


def _mean(values: list[float]) -> float | None:
    return float(np.mean(values)) if values else None


def timing_table(data: EvalData, cv: CVOutput, n_words: int, classifier_result_name: str) -> dict[str, Any]:
    """Mean seconds per stage, laid out as the paper's Table 3.

    Descriptor stages come from the per-feature descriptor timings (measured once per feature);
    codebook construction, BoF encoding and identification are measured in the folds.

    Args:
        data: the described features.
        cv: the cross-validation output.
        n_words: the N_w whose codebook times are reported.
        classifier_result_name: the configuration whose k-NN fit/predict times are reported.

    Returns:
        ``{"learning": {stage: seconds}, "identification": {stage: seconds}, "units": {...}}``.
    """
    def stage(key: str) -> float | None:
        return _mean([t[key] for t in data.timings if key in t])

    kp, pfh, th = stage("keypoints"), stage("pfh"), stage("th")
    tess = stage("tessellate") or stage("tessellation") or stage("mesh")
    s = cv.seconds.get(n_words, {})
    codebook = s["codebook"] / s["n_codebooks"] if s.get("n_codebooks") else None
    bof = s["bof"] / s["n_encoded"] if s.get("n_encoded") else None
    r = cv.results.get(classifier_result_name)
    fit = r.seconds.get("fit_per_fold") if r else None
    ident = r.seconds.get("predict_per_feature") if r else None
    learning = {"tessellation": tess, "keypoint_sampling": kp, "pfh": pfh, "th": th,
                "codebook_construction": codebook, "bof_vector": bof, "classifier_fit": fit}
    identification = {"tessellation": tess, "keypoint_sampling": kp, "pfh": pfh, "th": th, "bof_vector": bof,
                      "class_identification": ident}
    total = sum(v for v in identification.values() if v is not None)
    identification["total"] = total
    learning = {k: v for k, v in learning.items() if v is not None or k != "tessellation"}
    identification = {k: v for k, v in identification.items() if v is not None or k != "tessellation"}
    return {
        "learning": learning,
        "identification": identification,
        "units": {"learning": {"codebook_construction": "s per codebook (fold's training set)",
                               "classifier_fit": "s per fold", "*": "s per feature"},
                  "identification": {"*": "s per feature"}},
        "n_words": n_words,
        "mean_keypoints": float(np.mean(data.n_keypoints)) if len(data) else None,
    }
