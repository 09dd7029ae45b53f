"""Optional dependencies: imported when a feature needs them, failing with the extra to install.

The core (read, tessellate, describe, classify, write labels, mesh) needs OCP, gmsh, NumPy, SciPy and
scikit-learn only. Everything else is an extra of ``pyproject.toml``, and :func:`require` turns its
absence into one line that names the extra (trimesh style), e.g.
``ffc synth needs build123d: pip install 'ffc-cad[synth]'``.
"""

from __future__ import annotations

import importlib
from enum import Enum
from types import ModuleType

from ffc_cad.errors import FFCError

__all__ = ["Extra", "MissingExtra", "require"]


class Extra(str, Enum):
    """The extras of ``pyproject.toml`` that :func:`require` may name."""

    BUILD123D = "build123d"  # build123d 0.13 + OCP 8.0 (for OCP itself the hint names both flavours)
    CADQUERY = "cadquery"  # cadquery 2.8 + OCP 7.9
    SYNTH = "synth"
    MESHES = "meshes"
    PLOTS = "plots"


class MissingExtra(FFCError, ImportError):
    """An optional dependency is not installed; the message names the extra that brings it."""


def require(module: str, extra: Extra, needed_for: str) -> ModuleType:
    """Import ``module``, or fail naming the extra that installs it.

    Args:
        module: dotted module name, e.g. ``"pymeshlab"``.
        extra: the extra that installs it.
        needed_for: what the caller is doing, for the message (e.g. ``"reading STL/OBJ/PLY meshes"``).

    Returns:
        the imported module.

    Raises:
        MissingExtra: the module's top-level package is not installed. A module that is installed
            but fails to import raises its own error: that is a broken install, not a missing extra.
    """
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name is None or exc.name.split(".")[0] != module.split(".")[0]:
            raise
        hint = f"pip install 'ffc-cad[{extra.value}]'"
        if module.split(".")[0] == "OCP":  # either CAD flavour brings an OCP build
            hint = "pip install 'ffc-cad[build123d]', or 'ffc-cad[cadquery]' beside CadQuery 2.8"
        raise MissingExtra(f"{needed_for} needs {module.split('.')[0]}: {hint}") from None
