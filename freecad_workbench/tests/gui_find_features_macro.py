# GUI test of FFC_FindFeatures, run by tests/test_freecad_workbench.py::test_freecad_gui_find_features:
#   QTWEBENGINE_DISABLE_SANDBOX=1 FFC_NO_DIALOGS=1 FREECAD_USER_HOME=<dir with Mod/FFC> \
#   xvfb-run -a -s "-screen 0 1600x1200x24" freecad freecad_workbench/tests/gui_find_features_macro.py
# A plate with a boss and a rib (made with FreeCAD) and a plain block: FFC_FindFeatures runs the real
# `ffc extract` through QProcess, colours the two proposed features (one neutral colour each, outlines)
# and selects the first; FFC_NextFoundFeature selects the other; a face is removed from a group with
# FFC_SetFoundFeature; FFC_ClassifyFound classifies the groups as reviewed. Undo steps and the block
# (no features: empty proposal, no error) are checked too.
# Environment: FFC_GUI_OUT (folder for result.json and the screenshot; required), FFC_SCREENSHOT.
# Exit code: 0 when every check passed (os._exit: FreeCAD's own exit code would always be 0).

import os
import time

import FreeCAD
import FreeCADGui as Gui
from PySide import QtCore, QtGui

from ffc_workbench.guitest import Checks, pump, run_and_exit

OUT = os.environ.get("FFC_GUI_OUT") or "/tmp/ffc-gui-find-test"
os.makedirs(OUT, exist_ok=True)
SHOT = os.environ.get("FFC_SCREENSHOT") or os.path.join(OUT, "find-features.png")
check = Checks()
result = check.result


def selected(doc, obj):
    return sorted(int(n[4:]) for s in Gui.Selection.getSelectionEx(doc.Name)
                  if s.Object.Name == obj.Name for n in s.SubElementNames if n.startswith("Face"))


def same(c1, c2):
    return all(abs(a - b) < 2e-3 for a, b in zip(c1[:3], c2[:3]))


def run():
    import Part

    Gui.activateWorkbench("FFCWorkbench")
    from ffc_workbench import found as F, labels as L, testparts as T

    doc = FreeCAD.newDocument("FFCFind")
    obj = doc.addObject("Part::Feature", "Bracket")
    obj.Shape = T.plate_with_boss_and_rib()
    doc.recompute()
    boss, rib = T.boss_faces(obj.Shape), T.rib_faces(obj.Shape)
    check(len(boss) == 2 and len(rib) == 5, "test part has the expected boss and rib faces")
    Gui.ActiveDocument.ActiveView.viewIsometric()
    Gui.SendMsgToActiveView("ViewFit")
    Gui.Selection.clearSelection()
    Gui.Selection.addSelection(doc.Name, obj.Name)
    check(Gui.isCommandActive("FFC_FindFeatures"), "FFC_FindFeatures is active with an object selected")
    t0 = time.monotonic()
    Gui.runCommand("FFC_FindFeatures")
    result["find_s"] = round(time.monotonic() - t0, 2)
    pump()
    groups = F.stored_found(obj)
    result["found"] = groups
    check(sorted(map(sorted, groups)) == sorted([sorted(boss), sorted(rib)]),
          "FFCFound holds the boss and the rib, face for face")
    dc = list(obj.ViewObject.DiffuseColor)
    check(len(dc) == len(obj.Shape.Faces), "DiffuseColor has one entry per face")
    cols = [dc[g[0] - 1] for g in groups]
    check(all(same(dc[n - 1], cols[k]) for k, g in enumerate(groups) for n in g), "one colour per feature")
    check(not same(cols[0], cols[1]), "the two features have different colours")
    check(all(not same(c, L.colour_for(lab)) for c in cols for lab in ("boss", "rib", "other")),
          "review colours are not class colours")
    base = obj.ViewObject.ShapeColor
    rest = [i for i in range(1, len(dc) + 1) if not any(i in g for g in groups)]
    check(rest and all(same(dc[i - 1], base) for i in rest), "faces of no feature keep the shape colour")
    check(obj.ViewObject.LineWidth >= 2.0, "faces are outlined (line width)")
    check(selected(doc, obj) == sorted(groups[0]), "the first feature is selected")
    check(doc.UndoNames.count("FFC find features") == 1, "one undo step 'FFC find features'")
    Gui.runCommand("FFC_NextFoundFeature")
    check(selected(doc, obj) == sorted(groups[1]), "Next found feature selects the second feature")
    Gui.runCommand("FFC_NextFoundFeature")
    check(selected(doc, obj) == sorted(groups[0]), "... and wraps round to the first")
    Gui.ActiveDocument.ActiveView.saveImage(SHOT, 1200, 900, "White")
    check(os.path.getsize(SHOT) > 0, "screenshot written")
    # fix a group: drop one face of the first feature (the user's Ctrl+click), store it
    keep = sorted(groups[0])[:-1]
    Gui.Selection.clearSelection()
    for n in keep:
        Gui.Selection.addSelection(doc.Name, obj.Name, f"Face{n}")
    Gui.runCommand("FFC_SetFoundFeature")
    check(F.stored_found(obj)[0] == keep, "Set found feature replaces the group by the selection")
    dc2 = list(obj.ViewObject.DiffuseColor)
    dropped = sorted(groups[0])[-1]
    check(same(dc2[dropped - 1], base), "the dropped face loses its review colour")
    doc.undo()
    check(F.stored_found(obj) == groups, "undo restores the proposed group")
    Gui.Selection.clearSelection()
    Gui.Selection.addSelection(doc.Name, obj.Name)
    t0 = time.monotonic()
    Gui.runCommand("FFC_ClassifyFound")
    result["classify_s"] = round(time.monotonic() - t0, 2)
    pump()
    stored = L.stored_labels(obj)
    result["labels"] = {str(k): v for k, v in sorted(stored.items())}
    check(sorted(stored) == sorted(n for g in groups for n in g), "every found face is labelled")
    check(all(len({stored[n] for n in g}) == 1 for g in groups), "each found feature has one label")
    dc3 = list(obj.ViewObject.DiffuseColor)
    check(all(same(dc3[n - 1], L.colour_for(lab)) for n, lab in stored.items()), "faces coloured by class")
    check(doc.UndoNames.count("FFC classify") == 1, "one undo step 'FFC classify'")
    # a block with a blind hole: no protrusion, an empty proposal and no error dialog
    blk = doc.addObject("Part::Feature", "Block")
    blk.Shape = Part.makeBox(40, 30, 20, FreeCAD.Vector(100, 0, 0)).cut(
        Part.makeCylinder(4, 10, FreeCAD.Vector(120, 15, 10)))
    doc.recompute()
    from ffc_workbench import messages

    shown = []
    saved = (messages.info, messages.error)
    messages.info = lambda title, text: shown.append(("info", text))
    messages.error = lambda title, text: shown.append(("error", text))
    try:
        Gui.Selection.clearSelection()
        Gui.Selection.addSelection(doc.Name, blk.Name)
        Gui.runCommand("FFC_FindFeatures")
    finally:
        messages.info, messages.error = saved
    check(F.FOUND_PROP in blk.PropertiesList and F.stored_found(blk) == [], "a part without features: empty proposal")
    check(shown and shown[0][0] == "info" and "No protruding" in shown[0][1], "... told so, no error")


QtCore.QTimer.singleShot(0, lambda: run_and_exit(run, OUT, result))
