# GUI test of the FFC workbench's "FE mesh with rules", run by tests/test_freecad_femesh.py:
#   FFC_NO_DIALOGS=1 FREECAD_USER_HOME=<dir with Mod/FFC> FFC_GUI_OUT=<dir> \
#   xvfb-run -a -s "-screen 0 1600x1200x24" freecad freecad_workbench/tests/gui_femesh_macro.py
# Makes a plate with a boss and a rib, labels them (FFC_LabelBoss / FFC_LabelRib), runs FFC_FEMesh
# (the real `ffc mesh` through QProcess), checks the FEM mesh object (24 nodes on the boss's top rim,
# counts equal to the written .inp), the undo step, and saves a screenshot of the mesh over the part.
# Exit code: 0 when every check passed (os._exit).

import json
import math
import os
import time
import traceback

import FreeCAD
import FreeCADGui as Gui
from PySide import QtCore, QtGui

OUT = os.environ.get("FFC_GUI_OUT") or "/tmp/ffc-gui-femesh"
os.makedirs(OUT, exist_ok=True)
SHOT = os.environ.get("FFC_SCREENSHOT") or os.path.join(OUT, "femesh.png")
result = {"checks": [], "ok": False}


def check(cond, what):
    result["checks"].append({"check": what, "ok": bool(cond)})
    if not cond:
        raise AssertionError(what)


def pump(seconds=0.5):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        QtGui.QApplication.processEvents()
        time.sleep(0.02)


def run():
    rc = 1
    try:
        Gui.activateWorkbench("FFCWorkbench")
        from ffc_workbench import messages, testparts as T

        doc = FreeCAD.newDocument("FFCMesh")
        obj = doc.addObject("Part::Feature", "Bracket")
        obj.Shape = T.plate_with_boss_and_rib()
        doc.recompute()
        for lab, faces in (("boss", T.boss_faces(obj.Shape)), ("rib", T.rib_faces(obj.Shape))):
            Gui.Selection.clearSelection()
            for n in faces:
                Gui.Selection.addSelection(doc.Name, obj.Name, f"Face{n}")
            Gui.runCommand("FFC_Label" + lab.capitalize())
        Gui.Selection.clearSelection()
        Gui.Selection.addSelection(doc.Name, obj.Name)
        check(Gui.isCommandActive("FFC_FEMesh"), "FFC_FEMesh is active on a labelled object")
        out = os.path.join(OUT, "bracket.inp")
        saved = messages.ask_save
        messages.ask_save = lambda *a, **k: out
        try:
            t0 = time.monotonic()
            Gui.runCommand("FFC_FEMesh")
            result["mesh_s"] = round(time.monotonic() - t0, 2)
        finally:
            messages.ask_save = saved
        pump(0.3)
        check(os.path.isfile(out), "ffc mesh wrote the .inp")
        meshes = [o for o in doc.Objects if o.TypeId == "Fem::FemMeshObject"]
        check(len(meshes) == 1, "one FEM mesh object in the document")
        fm = meshes[0].FemMesh
        text = open(out).read()
        n_nodes = text.split("*ELEMENT")[0].count("\n") - 2
        result.update(nodes=fm.NodeCount, faces=fm.FaceCount)
        check(fm.NodeCount == n_nodes and fm.FaceCount > 100, "the FEM mesh holds the written nodes and shells")
        check("ELSET=BOSS_1" in text and "NSET=RIB_1" in text and "TYPE=S3" in text, "groups and S3 shells")
        # the boss (r 5 at x 18, y 20, top at z 16): its top rim carries 24 nodes, 15 degrees apart
        rim = sorted(math.degrees(math.atan2(p.y - 20, p.x - 18)) % 360 for p in fm.Nodes.values()
                     if abs(p.z - 16) < 1e-6 and abs(math.hypot(p.x - 18, p.y - 20) - 5) < 1e-6)
        steps = [b - a for a, b in zip(rim, rim[1:] + [rim[0] + 360])] if rim else []
        result["rim_nodes"] = len(rim)
        check(len(rim) == 24 and all(abs(s - 15) < 1e-4 for s in steps), "24 rim nodes at 15-degree steps")
        check(doc.UndoNames.count("FFC FE mesh") == 1, "one undo step 'FFC FE mesh'")
        Gui.Selection.clearSelection()
        view = Gui.ActiveDocument.ActiveView
        view.viewIsometric()
        Gui.SendMsgToActiveView("ViewFit")
        pump(1.0)
        view.saveImage(SHOT, 1200, 900, "White")
        check(os.path.getsize(SHOT) > 0, "screenshot written")
        doc.undo()
        check(not [o for o in doc.Objects if o.TypeId == "Fem::FemMeshObject"], "undo removes the FEM mesh")
        result["ok"] = True
        rc = 0
    except Exception:  # noqa: BLE001
        result["error"] = traceback.format_exc()
        traceback.print_exc()
    finally:
        try:
            with open(os.path.join(OUT, "result.json"), "w") as fh:
                json.dump(result, fh, indent=2)
        finally:
            os._exit(rc)


QtCore.QTimer.singleShot(0, run)
