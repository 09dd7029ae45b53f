"""Write a :class:`~ffc_cad.cad.femesh.gmsh_model.MeshData` as ``.inp`` (Abaqus / CalculiX), ``.vtu``
(meshio) or ``.msh`` (gmsh's own text, 4.1).

``.inp``: shells ``S3``/``S4`` (``S6``/``S8`` second order) for a surface mesh, ``C3D4``/``C3D10``
for a volume mesh, never gmsh's plane-stress ``CPS3``. ``ELSET=PART`` holds the whole part. Each
feature is an ``*ELSET`` (surface mesh: its shells; volume mesh: the tetrahedra with a face on the
feature) and an explicit ``*NSET`` of its nodes (CalculiX has no ``*NSET, ELSET=``).
``.vtu``: the elements of ``PART`` with integer cell data ``feature`` (index into the field data
``feature_names``, -1 for none) for a surface mesh.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from ffc_cad.cad.femesh.features import PART_GROUP
from ffc_cad.cad.femesh.gmsh_model import MeshData
from ffc_cad.errors import InputError
from ffc_cad.fileio import atomic_output, atomic_write_bytes

__all__ = ["write_mesh", "MESH_OUT_SUFFIXES", "feature_elements"]

MESH_OUT_SUFFIXES = (".inp", ".msh", ".vtu")
_ABAQUS = {"triangle": "S3", "quad": "S4", "triangle6": "S6", "quad8": "S8", "tetra": "C3D4", "tetra10": "C3D10"}


def _rows(values: np.ndarray, per_line: int = 16) -> str:
    """Comma-separated integers, at most ``per_line`` per line (Abaqus lines stay short)."""
    v = np.asarray(values, dtype=np.int64)
    lines = [", ".join(map(str, v[i:i + per_line])) for i in range(0, len(v), per_line)]
    return "\n".join(lines) + ("\n" if lines else "")


def _part_blocks(mesh: MeshData):
    dim = 3 if mesh.volume else 2
    return [b for b in mesh.blocks if b.dim == dim]


def feature_elements(mesh: MeshData, faces: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """Element numbers and node rows of a feature.

    Args:
        mesh: the mesh.
        faces: the feature's ``FaceN``.

    Returns:
        ``(element numbers (m,) int, node rows (k,) int)``: surface mesh: the shells on the faces;
        volume mesh: the volume elements with a whole face (3 corner nodes) on the feature's faces.
    """
    surf = [b for b in mesh.blocks if b.dim == 2 and b.entity in set(faces)]
    if not surf:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    nodes = np.unique(np.concatenate([b.nodes.ravel() for b in surf]))
    if not mesh.volume:
        return np.concatenate([b.ids for b in surf]), nodes
    corners = np.unique(np.concatenate([b.nodes[:, :3].ravel() for b in surf]))
    on = np.zeros(len(mesh.points), dtype=bool)
    on[corners] = True
    ids = [b.ids[on[b.nodes[:, :4]].sum(axis=1) >= 3] for b in _part_blocks(mesh)]
    return np.concatenate(ids), nodes


def _inp(mesh: MeshData) -> str:
    out = io.StringIO()
    out.write("** written by ffc mesh (ffc-cad)\n*NODE, NSET=NALL\n")
    n = len(mesh.points)
    table = np.column_stack([np.arange(1, n + 1), mesh.points])
    np.savetxt(out, table, fmt=["%d", "%.12g", "%.12g", "%.12g"], delimiter=", ")  # ccx: <= 20 chars per field
    by_type: dict[str, list] = {}
    for b in _part_blocks(mesh):
        by_type.setdefault(b.cell_type, []).append(b)
    for cell_type, blocks in by_type.items():
        out.write(f"*ELEMENT, TYPE={_ABAQUS[cell_type]}, ELSET={PART_GROUP}\n")
        ids = np.concatenate([b.ids for b in blocks])
        conn = np.concatenate([b.nodes for b in blocks]) + 1
        k = conn.shape[1]
        if k <= 15:
            np.savetxt(out, np.column_stack([ids, conn]), fmt="%d", delimiter=", ")
        else:  # pragma: no cover - no such element here; Abaqus lines hold 16 entries
            raise InputError(f"{cell_type} has too many nodes for one line")
    all_nodes = np.arange(1, n + 1)
    for name, (_, faces) in mesh.groups.items():
        if name == PART_GROUP:
            used = np.unique(np.concatenate([b.nodes.ravel() for b in _part_blocks(mesh)])) + 1
            out.write(f"*NSET, NSET={PART_GROUP}\n{_rows(used if len(used) < n else all_nodes)}")
            continue
        ids, nodes = feature_elements(mesh, faces)
        if len(ids):
            out.write(f"*ELSET, ELSET={name}\n{_rows(np.sort(ids))}")
        out.write(f"*NSET, NSET={name}\n{_rows(nodes + 1)}")
    return out.getvalue()


def _meshio(mesh: MeshData):
    import meshio

    blocks = _part_blocks(mesh)
    names = [g for g in mesh.groups if g != PART_GROUP]
    cells = [(b.cell_type, b.nodes) for b in blocks]
    feature = []
    face_group = {f: i for i, g in enumerate(names) for f in mesh.groups[g][1]}
    for b in blocks:
        feature.append(np.full(len(b.ids), face_group.get(b.entity, -1) if b.dim == 2 else -1, dtype=np.int32))
    m = meshio.Mesh(mesh.points, cells, cell_data={"feature": feature})
    m.field_data = {g: np.array([i, 2]) for i, g in enumerate(names)}
    return m


def write_mesh(mesh: MeshData, out: Path) -> None:
    """Write ``out`` atomically (nothing is left on failure).

    Raises:
        InputError: an unknown suffix.
    """
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix == ".inp":
        atomic_write_bytes(out, _inp(mesh).encode("ascii"))
    elif suffix == ".msh":
        if mesh.msh is None:
            raise InputError("the .msh text was not kept (mesh with msh=True)", out)
        atomic_write_bytes(out, mesh.msh)
    elif suffix == ".vtu":
        m = _meshio(mesh)
        with atomic_output(out) as tmp:
            m.write(str(tmp), file_format="vtu")
    else:
        raise InputError(f"unsupported mesh type {suffix or '(none)'} (expected {', '.join(MESH_OUT_SUFFIXES)})",
                         out)
