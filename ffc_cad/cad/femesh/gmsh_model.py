"""The whole part as a gmsh model: rules become transfinite curves and size fields; the result comes
back as plain arrays (:class:`MeshData`), so the writers and the check need no gmsh.

* Import: the part goes to gmsh as a BREP file (OCP and gmsh each carry their own OpenCASCADE, so no
  shape pointer crosses). Curves and surfaces are numbered like ``MapShapes`` edges and faces; both
  are verified (length / area and centre), surfaces by :mod:`ffc_cad.cad.tessellate`'s matcher.
* Rules: a curve with a fixed node count is transfinite (``N`` nodes, ``N - 1`` equal segments: on a
  circle, whose OCC parameter is its angle, equal angular steps). Around those curves the size grows
  from the curve's segment length to the global size at ``grading`` per element (``Distance`` ->
  ``Threshold`` fields, one per size class, so the cost does not grow with the number of curves);
  faces with a size rule get a ``Constant`` field; the ``Min`` of all is the background size.
* Groups: one physical group per feature (its surfaces) named ``<LABEL>_<id>``, and ``PART`` (every
  surface, or with a volume mesh every volume).
"""

from __future__ import annotations

import json
import math
import os
import signal
import tempfile
import time
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import OCP  # noqa: F401  # OCP before gmsh (see ffc_cad.cad.tessellate)
import gmsh
import numpy as np
from OCP.BRepGProp import BRepGProp
from OCP.BRepTools import BRepTools
from OCP.GProp import GProp_GProps
from ffc_cad.cad.occt import as_edge

from ffc_cad.cad._quiet import quiet_stdout
from ffc_cad.cad.femesh.features import PART_GROUP, LabelledFeature, group_name
from ffc_cad.cad.femesh.rules import MeshRules
from ffc_cad.cad.femesh.targets import RuleTargets, edge_table
from ffc_cad.cad.reader import CadPart
from ffc_cad.cad.tessellate import _GMSH_LOCK, _ensure_gmsh, _match_surfaces
from ffc_cad.workers import job_budget_s
from ffc_cad.errors import InputError

__all__ = ["MeshData", "ElementBlock", "mesh_with_gmsh", "mesh_in_process", "GMSH_TYPES"]

#: gmsh element type -> (meshio cell type, corner nodes, permutation from gmsh to VTK/Abaqus order)
GMSH_TYPES: dict[int, tuple[str, int, tuple[int, ...] | None]] = {
    2: ("triangle", 3, None),
    3: ("quad", 4, None),
    9: ("triangle6", 3, None),
    16: ("quad8", 4, None),
    4: ("tetra", 4, None),
    11: ("tetra10", 4, (0, 1, 2, 3, 4, 5, 6, 7, 9, 8)),  # gmsh swaps the last two mid-edge nodes
}


@dataclass
class ElementBlock:
    """Elements of one type on one gmsh entity.

    Attributes:
        cell_type: meshio name (``triangle``, ``quad``, ``triangle6``, ``quad8``, ``tetra``, ``tetra10``).
        dim: 2 or 3.
        entity: gmsh entity tag (surface tags are ``FaceN`` numbers after the mapping).
        ids: (m,) int element numbers (1-based, unique over the mesh).
        nodes: (m, k) int node rows (0-based), in VTK/Abaqus node order.
    """

    cell_type: str
    dim: int
    entity: int
    ids: np.ndarray
    nodes: np.ndarray


@dataclass
class MeshData:
    """A meshed part.

    Attributes:
        points: (n, 3) float node coordinates; node ``i`` has number ``i + 1``.
        blocks: element blocks of the surfaces (dim 2) and, for a volume mesh, the volumes (dim 3).
        groups: ``{name: (dim, entity tags)}``: features (surfaces = FaceN) and ``PART``.
        volume: a volume mesh.
        seconds: timings (import, rules, mesh).
        msh: the ``.msh`` text gmsh wrote, when asked for.
    """

    points: np.ndarray
    blocks: list[ElementBlock]
    groups: dict[str, tuple[int, list[int]]]
    volume: bool
    seconds: dict[str, float] = field(default_factory=dict)
    msh: bytes | None = None


def _verify_curves(part: CadPart, n_curves: int) -> None:
    """gmsh curve tag k must be MapShapes edge k (same length and centre), else the rules would land
    on the wrong edges."""
    emap, _ = edge_table(part)
    if emap.Extent() != n_curves:
        raise InputError(f"gmsh imported {n_curves} curves for {emap.Extent()} edges", part.path)
    xmin, ymin, zmin, xmax, ymax, zmax = gmsh.model.getBoundingBox(-1, -1)
    scale = max(math.dist((xmin, ymin, zmin), (xmax, ymax, zmax)), 1e-9)
    for k in range(1, n_curves + 1):
        props = GProp_GProps()
        BRepGProp.LinearProperties_s(as_edge(emap.FindKey(k)), props)
        c = props.CentreOfMass()
        gc = gmsh.model.occ.getCenterOfMass(1, k)
        if (abs(props.Mass() - gmsh.model.occ.getMass(1, k)) > 1e-6 * max(props.Mass(), 1.0)
                or math.dist((c.X(), c.Y(), c.Z()), gc) > 1e-6 * scale):
            raise InputError(f"gmsh curve {k} is not edge {k} of the part (numbering differs)", part.path)


def _size_fields(targets: RuleTargets, rules: MeshRules) -> None:
    """Background size: refined near fixed-count curves and on sized faces, graded to the global size."""
    g = rules.size_mm
    fields: list[int] = []
    by_class: dict[float, list[int]] = defaultdict(list)
    for t in [*targets.circles, *targets.edges]:
        seg = t.segment_mm
        if seg < g:
            # size classes 10% apart: a handful of fields whatever the number of curves
            cls = g * 0.9 ** math.ceil(math.log(seg / g) / math.log(0.9) - 1e-9)
            by_class[cls].append(t.edge)
    for size, curves in sorted(by_class.items()):
        dist = gmsh.model.mesh.field.add("Distance")
        gmsh.model.mesh.field.setNumbers(dist, "CurvesList", sorted(set(curves)))
        gmsh.model.mesh.field.setNumber(dist, "Sampling", 40)
        thr = gmsh.model.mesh.field.add("Threshold")
        gmsh.model.mesh.field.setNumber(thr, "InField", dist)
        gmsh.model.mesh.field.setNumber(thr, "SizeMin", size)
        gmsh.model.mesh.field.setNumber(thr, "SizeMax", g)
        gmsh.model.mesh.field.setNumber(thr, "DistMin", 0.5 * size)
        gmsh.model.mesh.field.setNumber(thr, "DistMax", 0.5 * size + (g - size) / (rules.grading - 1.0))
        fields.append(thr)
    by_size: dict[float, list[int]] = defaultdict(list)
    for face, size in targets.face_sizes.items():
        by_size[size].append(face)
    for size, faces in sorted(by_size.items()):
        const = gmsh.model.mesh.field.add("Constant")
        gmsh.model.mesh.field.setNumber(const, "VIn", size)
        gmsh.model.mesh.field.setNumber(const, "VOut", max(g, size))
        gmsh.model.mesh.field.setNumbers(const, "SurfacesList", sorted(faces))
        fields.append(const)
    const = gmsh.model.mesh.field.add("Constant")
    gmsh.model.mesh.field.setNumber(const, "VIn", g)
    gmsh.model.mesh.field.setNumber(const, "VOut", g)
    fields.append(const)
    low = gmsh.model.mesh.field.add("Min")
    gmsh.model.mesh.field.setNumbers(low, "FieldsList", fields)
    gmsh.model.mesh.field.setAsBackgroundMesh(low)


def _options(rules: MeshRules, volume: bool) -> None:
    for key, value in {
        "General.Terminal": 0,
        "General.Verbosity": 1,
        "Mesh.Algorithm": 6,
        "Mesh.Algorithm3D": 1,
        "Mesh.MeshSizeFromPoints": 0,
        "Mesh.MeshSizeFromCurvature": 0,
        "Mesh.MeshSizeExtendFromBoundary": 0,  # the size fields say it all (gmsh tutorial t10)
        "Mesh.MeshSizeMax": rules.size_mm,
        "Mesh.MaxNumThreads1D": 1, "Mesh.MaxNumThreads2D": 1, "Mesh.MaxNumThreads3D": 1,  # deterministic
        "Mesh.ElementOrder": rules.element_order,
        "Mesh.SecondOrderIncomplete": 1,  # 8-node quads (S8), not 9
        "Mesh.HighOrderOptimize": 0,
        "Mesh.RecombineAll": 1 if (rules.quads and not volume) else 0,
        "Mesh.RecombinationAlgorithm": 1,  # blossom, quad-dominant: keeps the transfinite node counts
        "Mesh.SaveAll": 0,
    }.items():
        gmsh.option.setNumber(key, value)


def _collect(tag_face: dict[int, int], volume: bool) -> tuple[np.ndarray, list[ElementBlock]]:
    node_tags, xyz, _ = gmsh.model.mesh.getNodes()
    lut = np.full(int(node_tags.max()) + 1, -1, dtype=np.int64)
    lut[node_tags.astype(np.int64)] = np.arange(len(node_tags))
    blocks: list[ElementBlock] = []
    dims = (2, 3) if volume else (2,)
    for dim in dims:
        for _, tag in gmsh.model.getEntities(dim):
            types, etags, enodes = gmsh.model.mesh.getElements(dim, tag)
            for t, ids, nodes in zip(types, etags, enodes):
                if int(t) not in GMSH_TYPES:
                    raise InputError(f"gmsh made elements of unsupported type {int(t)}")
                name, _, perm = GMSH_TYPES[int(t)]
                k = gmsh.model.mesh.getElementProperties(int(t))[3]
                conn = lut[nodes.astype(np.int64)].reshape(-1, k)
                if perm is not None:
                    conn = conn[:, perm]
                entity = tag_face[tag] if dim == 2 else tag
                blocks.append(ElementBlock(name, dim, entity, ids.astype(np.int64), conn))
    return xyz.reshape(-1, 3), blocks


def _save(mesh: MeshData, path: Path) -> None:
    arrays: dict[str, np.ndarray] = {
        "points": mesh.points,
        "meta": np.frombuffer(json.dumps({
            "blocks": [[b.cell_type, b.dim, b.entity] for b in mesh.blocks],
            "groups": mesh.groups, "volume": mesh.volume, "seconds": mesh.seconds}).encode(), dtype=np.uint8),
        "msh": np.frombuffer(mesh.msh or b"", dtype=np.uint8),
    }
    for i, b in enumerate(mesh.blocks):
        arrays[f"ids{i}"], arrays[f"nodes{i}"] = b.ids, b.nodes
    np.savez(path, **arrays)


def _load(path: Path, msh: bool) -> MeshData:
    with np.load(path) as z:
        meta = json.loads(z["meta"].tobytes().decode())
        blocks = [ElementBlock(t, d, e, z[f"ids{i}"], z[f"nodes{i}"]) for i, (t, d, e) in enumerate(meta["blocks"])]
        groups = {k: (int(v[0]), [int(x) for x in v[1]]) for k, v in meta["groups"].items()}
        return MeshData(z["points"], blocks, groups, bool(meta["volume"]), meta["seconds"],
                        z["msh"].tobytes() if msh else None)


def mesh_with_gmsh(part: CadPart, features: list[LabelledFeature], rules: MeshRules, targets: RuleTargets,
                   volume: bool, msh: bool, apply_rules: bool = True) -> MeshData:
    """:func:`mesh_in_process` in a forked child watched by a timeout (``FFC_MESH_TIMEOUT``, default 240 s
    per 100 faces): gmsh can loop for ever on some B-spline faces (with or without rules), and that must
    be a one-line error, not a hung command. The child is killed on the timeout and on any exception in
    the parent (Ctrl-C included), so no gmsh is left running.

    Raises:
        InputError: as :func:`mesh_in_process`, or the timeout.
    """
    timeout = job_budget_s() * max(1.0, part.n_faces / 100.0)
    with tempfile.TemporaryDirectory(prefix="ffc-femesh-") as tmp:
        out, err = Path(tmp) / "mesh.npz", Path(tmp) / "error.txt"
        with _GMSH_LOCK:
            pid = os.fork()
            if pid == 0:  # the child: mesh, write the arrays, leave without running any exit handler
                code = 0
                try:
                    _save(mesh_in_process(part, features, rules, targets, volume, msh, apply_rules), out)
                except InputError as exc:
                    err.write_text(str(exc)[len(exc.path) + 2:] if exc.path else str(exc))
                    code = 3
                except BaseException as exc:  # noqa: BLE001 - reported by the parent
                    err.write_text(f"gmsh failed: {exc.__class__.__name__}: {exc}")
                    code = 4
                os._exit(code)
            deadline = time.monotonic() + timeout
            finished = False
            try:
                while True:
                    done, status = os.waitpid(pid, os.WNOHANG)
                    if done:
                        finished = True
                        break
                    if time.monotonic() > deadline:
                        raise InputError(f"gmsh did not finish meshing the part within {timeout:.0f} s (set "
                                         "FFC_MESH_TIMEOUT to allow more)", part.path)
                    time.sleep(0.01)
            finally:
                if not finished:
                    os.kill(pid, signal.SIGKILL)
                    os.waitpid(pid, 0)
        if err.exists():
            raise InputError(err.read_text(), part.path)
        if not out.exists() or os.WEXITSTATUS(status) != 0:
            raise InputError("gmsh crashed while meshing the part", part.path)
        return _load(out, msh)


def mesh_in_process(part: CadPart, features: list[LabelledFeature], rules: MeshRules, targets: RuleTargets,
                    volume: bool, msh: bool, apply_rules: bool = True) -> MeshData:
    """Mesh the whole part with the rules, in this process.

    Args:
        part: the part.
        features: labelled features.
        rules: the rules (global size, grading, order, quads).
        targets: what the rules ask of the edges and faces (:func:`~ffc_cad.cad.femesh.targets.find_targets`).
        volume: tetrahedra (C3D4/C3D10) too.
        msh: also return gmsh's own ``.msh`` (format 4.1) of the physical groups.
        apply_rules: False meshes at the global size only (the benchmark's reference).

    Returns:
        the mesh as arrays.

    Raises:
        InputError: gmsh cannot import or mesh the part, or the numbering cannot be verified.
    """
    seconds: dict[str, float] = {}
    with tempfile.TemporaryDirectory(prefix="ffc-femesh-") as tmp:
        brep = Path(tmp) / "part.brep"
        BRepTools.Write_s(part.shape, str(brep))
        _ensure_gmsh()
        gmsh.clear()
        gmsh.model.add("ffc-mesh")
        t0 = time.perf_counter()
        try:
            with quiet_stdout():
                gmsh.model.occ.importShapes(str(brep), highestDimOnly=False)
                gmsh.model.occ.synchronize()
        except Exception as exc:  # gmsh raises a bare Exception with its last error message
            raise InputError(f"gmsh could not import the part: {exc}", part.path) from None
        surfaces = sorted(t for _, t in gmsh.model.getEntities(2))
        if volume and not gmsh.model.getEntities(3):
            raise InputError("--volume needs a closed solid; gmsh found no volume", part.path)
        xmin, ymin, zmin, xmax, ymax, zmax = gmsh.model.getBoundingBox(-1, -1)
        scale = max(math.dist((xmin, ymin, zmin), (xmax, ymax, zmax)), 1e-9)
        tag_face = _match_surfaces(part.faces, list(range(1, part.n_faces + 1)), surfaces, scale, part)
        face_tag = {f: t for t, f in tag_face.items()}
        seconds["import"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        _options(rules, volume)
        if apply_rules:
            _verify_curves(part, len(gmsh.model.getEntities(1)))
            for curve, n in sorted(targets.curve_nodes.items()):
                gmsh.model.mesh.setTransfiniteCurve(curve, n)
            if any(face_tag[f] != f for f in targets.face_sizes):
                targets = RuleTargets(targets.circles, targets.edges,
                                      {face_tag[f]: s for f, s in targets.face_sizes.items()})
            _size_fields(targets, rules)
        for feat in features:
            pg = gmsh.model.addPhysicalGroup(2, sorted(face_tag[n] for n in feat.faces))
            gmsh.model.setPhysicalName(2, pg, group_name(feat.label, feat.id))
        dim = 3 if volume else 2
        pg = gmsh.model.addPhysicalGroup(dim, sorted(t for _, t in gmsh.model.getEntities(dim)))
        gmsh.model.setPhysicalName(dim, pg, PART_GROUP)
        seconds["rules"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        try:
            with quiet_stdout():
                gmsh.model.mesh.generate(dim)
                if rules.element_order > 1:
                    gmsh.model.mesh.setOrder(rules.element_order)
        except Exception as exc:
            raise InputError(f"gmsh could not mesh the part: {exc}", part.path) from None
        seconds["mesh"] = time.perf_counter() - t0
        points, blocks = _collect(tag_face, volume)
        groups: dict[str, tuple[int, list[int]]] = {
            group_name(f.label, f.id): (2, sorted(f.faces)) for f in features}
        groups[PART_GROUP] = (dim, sorted(t for _, t in gmsh.model.getEntities(dim)) if volume
                              else list(range(1, part.n_faces + 1)))
        text = None
        if msh:
            out = Path(tmp) / "mesh.msh"
            gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
            gmsh.option.setNumber("Mesh.Binary", 0)
            gmsh.write(str(out))
            text = out.read_bytes()
        gmsh.clear()
    return MeshData(points, blocks, groups, volume, seconds, text)
