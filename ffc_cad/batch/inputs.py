"""The parts of a batch: a folder of STEP/BREP files, or a text file listing them."""

from __future__ import annotations

import enum
from dataclasses import dataclass
from pathlib import Path

from ffc_cad.errors import InputError

__all__ = ["PART_SUFFIXES", "FeatureSource", "BatchInput", "find_inputs"]

PART_SUFFIXES = (".step", ".stp", ".brep", ".brp")


class FeatureSource(str, enum.Enum):
    """Where a part's features come from."""

    MAP_OR_AUTO = "map-or-auto"  #: ``PART.features.json`` when present, else automatic extraction
    AUTO = "auto"  #: always automatic extraction
    MAPS = "maps"  #: always the map; a part without one is an error


@dataclass(frozen=True)
class BatchInput:
    """One part of the batch.

    Attributes:
        name: output base name (the part's file stem).
        path: the part file, as listed.
        map_path: its ``PART.features.json`` when the features come from a map, else None.
    """

    name: str
    path: Path
    map_path: Path | None


def _feature_map_of(part: Path) -> Path:
    return part.with_name(f"{part.stem}.features.json")


def _list_file(path: Path) -> list[Path]:
    """Paths in a list file: one a line, relative to the list's folder; blank lines and ``#`` ignored."""
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read the list of parts ({exc.__class__.__name__})", path) from None
    out = []
    for line in lines:
        line = line.strip()
        if line and not line.startswith("#"):
            p = Path(line).expanduser()
            out.append(p if p.is_absolute() else path.parent / p)
    return out


def find_inputs(source: str | Path, features: FeatureSource = FeatureSource.MAP_OR_AUTO) -> list[BatchInput]:
    """The parts named by a folder (its ``*.step``/``*.stp``/``*.brep`` files, sorted) or a list file.

    A listed file that is missing or unreadable stays in the batch: it is reported as that part's
    error, and never stops the batch.

    Raises:
        InputError: no such folder or list, no parts, or two parts with the same name (their
            outputs would overwrite each other).
    """
    src = Path(source)
    if src.is_dir():
        parts = sorted(p for p in src.iterdir() if p.suffix.lower() in PART_SUFFIXES and p.is_file())
    elif src.is_file():
        parts = _list_file(src)
    else:
        raise InputError("no such folder or list of parts", src)
    if not parts:
        raise InputError(f"no parts ({', '.join(PART_SUFFIXES)}) to classify", src)
    seen: dict[str, Path] = {}
    out = []
    for p in parts:
        if p.stem in seen:
            raise InputError(f"two parts are named {p.stem!r} ({seen[p.stem]} and {p}): their outputs would collide",
                             src)
        seen[p.stem] = p
        fmap = _feature_map_of(p)
        use_map = features is FeatureSource.MAPS or (features is FeatureSource.MAP_OR_AUTO and fmap.is_file())
        out.append(BatchInput(p.stem, p, fmap if use_map else None))
    return out
