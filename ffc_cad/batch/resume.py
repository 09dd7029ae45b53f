"""Resuming: a part is done when its report carries the key of the same input, model and settings."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

__all__ = ["sha256", "job_key", "done_report"]


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def job_key(part_sha: str, map_sha: str | None, model_sha: str, params: dict[str, Any], mesh: bool) -> str:
    """The resume key: changes when the part, its map, the model, its parameters, ``--mesh`` or ffc-cad do."""
    from ffc_cad import __version__

    blob = json.dumps({"ffc_cad": __version__, "part": part_sha, "map": map_sha, "model": model_sha,
                       "params": params, "mesh": mesh}, sort_keys=True)
    return sha256(blob.encode("utf-8"))


def done_report(report_path: Path, key: str, needed: list[Path]) -> dict[str, Any] | None:
    """The report at ``report_path`` when it was written for ``key`` and all ``needed`` outputs exist."""
    try:
        data = json.loads(Path(report_path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or (data.get("batch") or {}).get("key") != key:
        return None
    if not all(p.is_file() for p in needed):
        return None
    return data
