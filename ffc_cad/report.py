"""The classification report (``ffc-report/1``) and the human-readable table."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ffc_cad import __version__
from ffc_cad.fileio import atomic_write_text

__all__ = ["REPORT_FORMAT", "FeatureResult", "ClassificationReport"]

REPORT_FORMAT = "ffc-report/1"
TIMING_KEYS = ("tessellate", "keypoints", "pfh", "th", "shape", "casting", "bof", "classify")


@dataclass
class FeatureResult:
    """The outcome for one feature.

    Attributes:
        id: feature id from the map.
        faces: its faces, ``["Face7", ...]`` (empty for mesh input).
        label: predicted class; None when the feature could not be classified (see ``error``).
        confidence: fraction of the K_N neighbours that voted for ``label``.
        votes: vote fraction per class.
        n_vertices, n_keypoints: mesh and key point counts.
        edge_stats_mm: edge-length statistics of the dense mesh.
        timings_s: seconds per stage.
        true_label: the map's label, when it had one.
        error: why the feature could not be meshed or described (then ``label`` is None).
        mesh: how it was meshed: ``strategy``, ``edge_mm``, ``area_mm2``, ``failed`` strategies.
        uncertain: the confidence is below ``Params.abstain_below``: the label is only a best guess.
        neighbours: the K_N nearest training features, nearest first, as ``{"id", "label"}`` (the model's
            ``training.feature_ids``: ``PART.step#feature-id`` of its training set).
    """

    id: str
    faces: list[str]
    label: str | None
    confidence: float
    votes: dict[str, float]
    n_vertices: int
    n_keypoints: int
    edge_stats_mm: dict[str, float]
    timings_s: dict[str, float]
    true_label: str | None = None
    error: str | None = None
    mesh: dict[str, Any] = field(default_factory=dict)
    uncertain: bool = False
    neighbours: list[dict[str, str]] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "id": self.id,
            "faces": list(self.faces),
            "label": self.label,
            "confidence": round(float(self.confidence), 4),
            "votes": {k: round(float(v), 4) for k, v in self.votes.items()},
            "n_vertices": int(self.n_vertices),
            "n_keypoints": int(self.n_keypoints),
            "mean_edge_mm": round(float(self.edge_stats_mm.get("mean", 0.0)), 4),
            "edge_stats_mm": {k: round(float(v), 4) for k, v in self.edge_stats_mm.items()},
            "timings_s": {k: round(float(self.timings_s.get(k, 0.0)), 4) for k in TIMING_KEYS},
        }
        out["uncertain"] = bool(self.uncertain)
        out["neighbours"] = [dict(n) for n in self.neighbours]
        if self.true_label is not None:
            out["true_label"] = self.true_label
        if self.mesh:
            out["mesh"] = {k: (round(float(v), 4) if isinstance(v, float) else v) for k, v in self.mesh.items()}
        if self.error is not None:
            out["error"] = self.error
        return out


@dataclass
class ClassificationReport:
    """All features of one part."""

    part: str
    model: dict[str, Any]
    features: list[FeatureResult] = field(default_factory=list)
    labeled_step: str | None = None
    surface_model: bool = False  #: the part had faces but no solid (sewn; normals follow the faces)

    def labels(self) -> dict[str, str | None]:
        """``{feature id: label}`` (None for a feature that could not be classified)."""
        return {f.id: f.label for f in self.features}

    def failed(self) -> list[FeatureResult]:
        """The features that could not be classified."""
        return [f for f in self.features if f.error is not None]

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "format": REPORT_FORMAT,
            "ffc_version": __version__,
            "part": self.part,
            "model": self.model,
            "surface_model": bool(self.surface_model),
            "features": [f.to_dict() for f in self.features],
        }
        if self.labeled_step:
            out["labeled_step"] = self.labeled_step
        return out

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2) + "\n"

    def write(self, path: Path) -> None:
        atomic_write_text(Path(path), self.to_json())

    def table(self) -> str:
        """A fixed-width table: feature, faces, label, confidence, vertices, seconds."""
        rows = [("feature", "faces", "label", "confidence", "vertices", "time_s")]
        for f in self.features:
            faces = ",".join(f.faces)
            if len(faces) > 28:
                faces = faces[:25] + "..."
            total = sum(f.timings_s.get(k, 0.0) for k in TIMING_KEYS)
            label = f.label if f.true_label in (None, f.label) else f"{f.label} (map: {f.true_label})"
            if f.label is None:
                label = "FAILED (see report)"
            label += " (uncertain)" if f.uncertain else ""
            rows.append((f.id, faces or "-", label, f"{f.confidence:.2f}", str(f.n_vertices), f"{total:.2f}"))
        widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
        lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]
        lines.insert(1, "  ".join("-" * w for w in widths))
        return "\n".join(lines)
