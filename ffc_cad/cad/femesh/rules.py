"""Meshing rules per feature class, read from a TOML file (see ``ffc_cad/data/mesh_rules.toml``).

The vocabulary is the one meshing people know from batch meshers: an element size, a number of nodes
around holes (here an angular step), a node spacing along edges. Any class can carry any rule; an
unknown key or a value of the wrong type is an :class:`~ffc_cad.errors.InputError` naming the file.
"""

from __future__ import annotations

import math
try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any

from ffc_cad.errors import InputError

__all__ = ["ClassRules", "MeshRules", "default_rules_path", "load_rules", "rules_from_dict"]


@dataclass(frozen=True)
class ClassRules:
    """Rules of one feature class (None: no such rule).

    Attributes:
        size_mm: element size on the class's faces.
        nodes_around_step_deg: angular node step on every circular edge of the class's faces.
        ridge_max_spacing_mm: largest node spacing on every convex edge (and round-crest boundary).
    """

    size_mm: float | None = None
    nodes_around_step_deg: float | None = None
    ridge_max_spacing_mm: float | None = None


@dataclass(frozen=True)
class MeshRules:
    """All rules of a meshing run.

    Attributes:
        size_mm: global element size.
        grading: size growth factor per element away from refined edges (> 1).
        element_order: 1 or 2.
        quads: quad-dominant surface mesh.
        classes: ``{label: ClassRules}``.
        source: the file the rules came from (None: built in code).
    """

    size_mm: float = 2.0
    grading: float = 1.3
    element_order: int = 1
    quads: bool = False
    classes: dict[str, ClassRules] = field(default_factory=dict)
    source: Path | None = None

    def for_class(self, label: str) -> ClassRules:
        """The rules of ``label`` (no rule at all when the file does not name the class)."""
        return self.classes.get(label, ClassRules())

    def with_size(self, size_mm: float | None) -> "MeshRules":
        """A copy with another global size (None: unchanged)."""
        if size_mm is None:
            return self
        return replace(self, size_mm=_positive(size_mm, "--size", None))


_CLASS_KEYS = {"size_mm", "nodes_around_step_deg", "ridge_max_spacing_mm"}
_DEFAULT_KEYS = {"size_mm", "grading", "element_order", "quads"}


def _positive(value: Any, key: str, path: Path | None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise InputError(f"{key} must be a number > 0, got {value!r}", path)
    return float(value)


def rules_from_dict(data: dict[str, Any], path: Path | None = None) -> MeshRules:
    """Validate parsed TOML.

    Args:
        data: ``{section: {key: value}}``.
        path: the file, for messages.

    Returns:
        the rules.

    Raises:
        InputError: an unknown key, a non-table section or a bad value (the message names it).
    """
    default = data.get("default", {})
    if not isinstance(default, dict):
        raise InputError("[default] must be a table", path)
    unknown = sorted(set(default) - _DEFAULT_KEYS)
    if unknown:
        raise InputError(f"unknown key {unknown[0]!r} in [default] (known: {', '.join(sorted(_DEFAULT_KEYS))})", path)
    size = _positive(default.get("size_mm", 2.0), "[default] size_mm", path)
    grading = _positive(default.get("grading", 1.3), "[default] grading", path)
    if grading <= 1.0:
        raise InputError(f"[default] grading must be > 1, got {grading}", path)
    order = default.get("element_order", 1)
    if order not in (1, 2) or isinstance(order, bool):
        raise InputError(f"[default] element_order must be 1 or 2, got {order!r}", path)
    quads = default.get("quads", False)
    if not isinstance(quads, bool):
        raise InputError(f"[default] quads must be true or false, got {quads!r}", path)
    classes: dict[str, ClassRules] = {}
    for label, table in data.items():
        if label == "default":
            continue
        if not isinstance(table, dict):
            raise InputError(f"{label!r} must be a table [{label}] of rules", path)
        unknown = sorted(set(table) - _CLASS_KEYS)
        if unknown:
            raise InputError(f"unknown key {unknown[0]!r} in [{label}] (known: {', '.join(sorted(_CLASS_KEYS))})",
                             path)
        values = {k: _positive(v, f"[{label}] {k}", path) for k, v in table.items()}
        step = values.get("nodes_around_step_deg")
        if step is not None and step > 180.0:
            raise InputError(f"[{label}] nodes_around_step_deg must be <= 180, got {step}", path)
        classes[label] = ClassRules(**values)
    return MeshRules(size_mm=size, grading=grading, element_order=int(order), quads=quads, classes=classes,
                     source=path)


def default_rules_path() -> Path:
    """The bundled rules file (the paper's rules)."""
    return Path(str(resources.files("ffc_cad") / "data" / "mesh_rules.toml"))


def load_rules(path: str | Path | None = None) -> MeshRules:
    """Read a rules file (default: the bundled one).

    Raises:
        InputError: missing file, not TOML, or bad rules.
    """
    p = Path(path) if path is not None else default_rules_path()
    if not p.is_file():
        raise InputError("rules file not found", p)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"not a TOML rules file: {exc}", p) from None
    return rules_from_dict(data, p)
