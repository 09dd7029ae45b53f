"""Feature-rule FE meshing: the whole part meshed by gmsh, each labelled feature's rules applied to its
edges and faces, per-feature groups, solver-ready output, and the rules measured on the written file.

Modules, in data-flow order: :mod:`.rules` (the TOML rules), :mod:`.features` (labelled features and
their group names), :mod:`.targets` (which edges each rule applies to), :mod:`.gmsh_model` (the gmsh
run), :mod:`.writers` (.inp / .vtu / .msh), :mod:`.check` (the measured rules).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from ffc_cad.cad.femesh.check import CheckResult, check_mesh
from ffc_cad.cad.femesh.features import LabelledFeature
from ffc_cad.cad.femesh.gmsh_model import MeshData, mesh_with_gmsh
from ffc_cad.cad.femesh.rules import MeshRules
from ffc_cad.cad.femesh.targets import RuleTargets, find_targets
from ffc_cad.cad.femesh.writers import MESH_OUT_SUFFIXES, write_mesh
from ffc_cad.cad.reader import CadPart
from ffc_cad.errors import InputError

__all__ = ["MeshResult", "mesh_features", "MESH_OUT_SUFFIXES"]


@dataclass
class MeshResult:
    """What :func:`mesh_features` made.

    Attributes:
        out: the mesh file written.
        n_nodes, n_elements: counts of the written mesh (elements of ``PART``).
        groups: group names (features and ``PART``).
        targets: the rule targets applied.
        check: the measured rules (None without ``check``).
        seconds: timings (targets, import, rules, mesh, write, check, total).
    """

    out: Path
    n_nodes: int
    n_elements: int
    groups: list[str]
    targets: RuleTargets
    check: CheckResult | None = None
    seconds: dict[str, float] = field(default_factory=dict)


def mesh_features(part: CadPart, features: list[LabelledFeature], rules: MeshRules, out: Path, *,
                  volume: bool = False, check: bool = False) -> MeshResult:
    """Mesh ``part`` with the rules of its labelled features and write ``out``.

    Args:
        part: the part.
        features: checked labelled features.
        rules: the rules (global size already set).
        out: ``.inp``, ``.msh`` or ``.vtu``.
        volume: tetrahedra instead of a surface mesh.
        check: measure the rules on the written file.

    Returns:
        the result.

    Raises:
        InputError, OutputError: unsupported output, a part gmsh cannot mesh, an unwritable path.
    """
    t_all = time.perf_counter()
    out = Path(out)
    if out.suffix.lower() not in MESH_OUT_SUFFIXES:
        raise InputError(f"unsupported mesh type {out.suffix or '(none)'} (expected {', '.join(MESH_OUT_SUFFIXES)})",
                         out)
    t0 = time.perf_counter()
    targets = find_targets(part, features, rules)
    t_targets = time.perf_counter() - t0
    mesh: MeshData = mesh_with_gmsh(part, features, rules, targets, volume, msh=out.suffix.lower() == ".msh")
    t0 = time.perf_counter()
    write_mesh(mesh, out)
    seconds = {"targets": t_targets, **mesh.seconds, "write": time.perf_counter() - t0}
    dim = 3 if volume else 2
    result = MeshResult(out, len(mesh.points), sum(len(b.ids) for b in mesh.blocks if b.dim == dim),
                        list(mesh.groups), targets, seconds=seconds)
    if check:
        t0 = time.perf_counter()
        result.check = check_mesh(out, part, targets)
        seconds["check"] = time.perf_counter() - t0
    seconds["total"] = time.perf_counter() - t_all
    return result
