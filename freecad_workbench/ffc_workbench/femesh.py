"""The workbench side of ``ffc mesh`` (no GUI code here): the object's stored labels become a labelled
feature map, ``ffc mesh`` writes the FE mesh with the rules, ``Fem.read`` loads it into a
``Fem::FemMeshObject`` shown over the part, in one undo step."""

from __future__ import annotations

import os
import shutil
import tempfile

import FreeCAD

from ffc_workbench import actions, pipeline, prefs, runner
from ffc_workbench import labels as L

MESH_SUFFIXES = (".inp", ".unv")  #: what Fem.read loads and ffc mesh writes (.inp) or FreeCAD reads (.unv)


def mesh_object(obj, out_path: str, volume: bool = False, rules: str | None = None, size_mm: float | None = None,
                run=None, timeout: float | None = None):
    """Write the FE mesh of ``obj`` with the rules of its labelled features and load it into the document.

    Args:
        obj: a Part object with stored (valid) FFC labels.
        out_path: the ``.inp`` to write.
        volume: tetrahedra (C3D4) instead of shells (S3).
        rules: a rules TOML (None: ffc's bundled paper rules).
        size_mm: global element size (None: the rules').
        run: ``run(args, timeout)`` (default: the QProcess runner).
        timeout: seconds (default: the ``MeshTimeout`` parameter, 900).

    Returns:
        ``(the Fem::FemMeshObject, the CLI's stdout)``.

    Raises:
        ValueError: no valid labels or a wrong suffix. runner.FFCRunError: the CLI failed.
    """
    import Fem

    if not out_path.lower().endswith(".inp"):
        raise ValueError(f"the FE mesh is written as .inp (got {out_path})")
    check = L.check_labels(obj)
    for p in check.problems:
        actions.warn("FFC: " + p)
    if not check.valid:
        raise ValueError(f"{obj.Label} has no valid labels (classify or label faces first)")
    from ffc_workbench.export import labelled_features

    feats = labelled_features(obj, check.valid)
    run = run or runner.run
    work = tempfile.mkdtemp(prefix="ffc-mesh-")
    try:
        part = pipeline.export_brep(obj.Shape, os.path.join(work, "part.brep"))
        ids = [f"{lab}-{[x for x, _ in feats[:i + 1]].count(lab)}" for i, (lab, _) in enumerate(feats)]
        fmap = pipeline.feature_map("part.brep", [g for _, g in feats], labels=[lab for lab, _ in feats], ids=ids)
        map_path = os.path.join(work, "part.features.json")
        pipeline.write_json(map_path, fmap)
        out_path = os.path.abspath(out_path)
        args = ["mesh", part, "--labels", map_path, "--out", out_path]
        if volume:
            args.append("--volume")
        if rules:
            args += ["--rules", rules]
        if size_mm:
            args += ["--size", f"{size_mm:g}"]
        res = run(args, timeout or max(5, prefs.get_int("MeshTimeout", 900)))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    if not os.path.isfile(out_path):
        raise runner.FFCRunError(f"ffc mesh reported success but wrote no mesh ({out_path}).")
    doc = obj.Document
    with actions.transaction(doc, "FFC FE mesh"):
        mesh = doc.addObject("Fem::FemMeshObject", obj.Name + "_FEMesh")
        mesh.Label = obj.Label + " FE mesh"
        mesh.FemMesh = Fem.read(out_path)  # the BREP had the object's placement applied: global coordinates
        doc.recompute()
        if FreeCAD.GuiUp and getattr(mesh, "ViewObject", None) is not None:
            vo = mesh.ViewObject
            for prop, value in (("DisplayMode", "Wireframe"), ("LineWidth", 1.0)):
                try:
                    setattr(vo, prop, value)
                except Exception:  # noqa: BLE001 - view properties differ between FreeCAD versions
                    pass
    actions.log(f"FFC: {obj.Label}: FE mesh {out_path}: {mesh.FemMesh.NodeCount} nodes "
                f"({res.stdout.strip().splitlines()[0] if res.stdout.strip() else ''})")
    return mesh, res.stdout
