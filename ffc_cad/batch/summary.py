"""The batch summary: ``summary.jsonl`` (one JSON object per part) and ``summary.csv``.

While the batch runs, each finished part is appended to ``.summary.jsonl.partial`` (a journal to
watch; resuming does not need it: the reports carry the resume key). At the end both summary files
are written atomically, in input order.
"""

from __future__ import annotations

import csv
import enum
import io
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from ffc_cad.fileio import atomic_write_text

__all__ = ["PartStatus", "SummaryRow", "Journal", "write_summary", "SUMMARY_JSONL", "SUMMARY_CSV"]

SUMMARY_JSONL = "summary.jsonl"
SUMMARY_CSV = "summary.csv"
JOURNAL = ".summary.jsonl.partial"
CSV_FIELDS = ("part", "status", "n_features", "labels", "seconds", "error", "report")


class PartStatus(str, enum.Enum):
    OK = "ok"  #: classified in this run
    SKIPPED = "skipped"  #: done before with the same input, model and settings
    FAILED = "failed"  #: bad file, error, dead worker or time limit: see ``error``


@dataclass
class SummaryRow:
    """One part's line of the summary."""

    part: str
    status: PartStatus
    n_features: int = 0
    labels: dict[str, str] = field(default_factory=dict)
    seconds: float = 0.0
    error: str | None = None
    report: str | None = None

    def to_dict(self) -> dict[str, Any]:
        return {"part": self.part, "status": self.status.value, "n_features": self.n_features,
                "labels": dict(self.labels), "seconds": round(self.seconds, 3), "error": self.error,
                "report": self.report}

    @classmethod
    def from_report(cls, part: str, status: PartStatus, report: dict[str, Any], seconds: float,
                    report_path: Path) -> "SummaryRow":
        feats = report.get("features") or []
        return cls(part, status, len(feats), {f["id"]: f["label"] for f in feats}, seconds, None, str(report_path))


class Journal:
    """Append-only ``.summary.jsonl.partial`` in the output folder, flushed per line."""

    def __init__(self, out_dir: Path) -> None:
        self.path = Path(out_dir) / JOURNAL
        self._fh: TextIO | None = open(self.path, "w", encoding="utf-8")

    def add(self, row: SummaryRow) -> None:
        if self._fh is not None:
            self._fh.write(json.dumps(row.to_dict()) + "\n")
            self._fh.flush()

    def close(self, remove: bool) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None
        if remove:
            self.path.unlink(missing_ok=True)


def write_summary(out_dir: Path, rows: list[SummaryRow]) -> tuple[Path, Path]:
    """Write ``summary.jsonl`` and ``summary.csv`` atomically; returns their paths."""
    jsonl, csv_path = Path(out_dir) / SUMMARY_JSONL, Path(out_dir) / SUMMARY_CSV
    atomic_write_text(jsonl, "".join(json.dumps(r.to_dict()) + "\n" for r in rows))
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=CSV_FIELDS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        d = r.to_dict()
        d["labels"] = ";".join(f"{k}={v}" for k, v in r.labels.items())
        d["error"] = d["error"] or ""
        d["report"] = d["report"] or ""
        w.writerow(d)
    atomic_write_text(csv_path, buf.getvalue())
    return jsonl, csv_path
