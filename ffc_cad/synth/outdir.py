"""The output folder of ``ffc synth``: a new or empty folder, or, when told to overwrite, its own earlier output.

A folder that already holds parts would mix old and new ones, and ``ffc train`` would silently pick
up both. So a non-empty folder is refused, and ``overwrite`` replaces only what an earlier
``ffc synth`` wrote there (the files its ``manifest.json`` lists): a folder holding anything else is
refused even then, and nothing is deleted.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from ffc_cad import fileio
from ffc_cad.errors import OutputError

__all__ = ["MANIFEST", "prepare_output_dir"]

MANIFEST = "manifest.json"
_ALSO_OURS = (MANIFEST, "gallery.png")


def _own_files(out: Path) -> set[str]:
    """Names that an earlier ``ffc synth`` wrote into ``out`` (from its manifest); empty when there is none."""
    try:
        manifest = json.loads((out / MANIFEST).read_text(encoding="utf-8"))
        records = manifest["records"] if str(manifest.get("format", "")).startswith("ffc-synth-manifest/") else []
        names = {str(r[key]) for r in records for key in ("step", "features")}
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return set()
    return names | set(_ALSO_OURS) if names else set()


def prepare_output_dir(out_dir: str | os.PathLike[str], overwrite: bool) -> Path:
    """Create ``out_dir``, or check that it may be written, before any part is built.

    Args:
        out_dir: the folder.
        overwrite: allow a folder that holds only an earlier ``ffc synth`` output; that output is deleted.

    Returns:
        The folder, existing and empty.

    Raises:
        OutputError: not a folder, not creatable or writable, or not empty (without ``overwrite``, or
            holding files no ``ffc synth`` wrote).
    """
    out = fileio.prepare_output_dir(out_dir)
    present = sorted(p.name for p in out.iterdir())
    if not present:
        return out
    if not overwrite:
        raise OutputError(f"output folder is not empty ({len(present)} entries, e.g. {present[0]}); "
                          "use an empty folder, or --overwrite to replace an earlier ffc synth output", out)
    own = _own_files(out)
    foreign = [n for n in present if n not in own]
    if foreign:
        why = "it holds no ffc synth manifest" if not own else f"{foreign[0]} was not written by ffc synth"
        raise OutputError(f"refusing to overwrite: {why}", out)
    for name in present:
        target = out / name
        if target.is_dir() and not target.is_symlink():
            raise OutputError(f"refusing to overwrite: {name} is a folder", out)
    for name in present:
        (out / name).unlink()
    return out
