# GUI test of the FFC workbench, run by tests/test_freecad_workbench.py:
#   QTWEBENGINE_DISABLE_SANDBOX=1 FFC_NO_DIALOGS=1 FREECAD_USER_HOME=<dir with Mod/FFC> \
#   xvfb-run -a -s "-screen 0 1600x1200x24" freecad freecad_workbench/tests/gui_classify_macro.py
# Opens a part (STEP made with FreeCAD), selects the faces of its boss and its rib, runs
# FFC_ClassifySelection (the real ffc CLI), checks FFCLabels and the per-face colours, saves and
# reopens the document, shows the legend and saves screenshots.
# Environment: FFC_GUI_OUT (folder for the part, document, screenshots and result.json; required),
# FFC_SCREENSHOT (3D view PNG, default <out>/view.png), FFC_SCREENSHOT_WINDOW (main window PNG).
# Exit code: 0 when every check passed (os._exit: FreeCAD's own exit code would always be 0).

import json
import os
import time

import FreeCAD
import FreeCADGui as Gui
from PySide import QtCore, QtGui

from ffc_workbench.guitest import Checks, pump, run_and_exit

OUT = os.environ.get("FFC_GUI_OUT") or "/tmp/ffc-gui-test"
os.makedirs(OUT, exist_ok=True)
SHOT = os.environ.get("FFC_SCREENSHOT") or os.path.join(OUT, "view.png")
SHOT_WIN = os.environ.get("FFC_SCREENSHOT_WINDOW") or os.path.join(OUT, "window.png")
check = Checks()
result = check.result


def training_commands(T, L):
    """FFC_ExportTrainingSet, FFC_Train and FFC_ExportLabeledStep through the GUI commands (the real
    CLI through QProcess); only the file dialogs are replaced by fixed answers."""
    import Part
    from ffc_workbench import messages, prefs

    doc = FreeCAD.newDocument("FFCTrain")
    for k, (r, h, w) in enumerate([(5, 10, 3), (5, 9, 3), (6, 12, 4), (5.5, 10, 3.5)]):
        o = doc.addObject("Part::Feature", f"Part{k}")
        o.Shape = Part.makeBox(60, 40, 6).fuse(
            [Part.makeCylinder(r, h, T.V(15, 20, 6)), Part.makeBox(28, w, h * 0.8, T.V(27, 20 - w / 2, 6))]
        ).removeSplitter()
        doc.recompute()
        for lab, faces in (("boss", T.boss_faces(o.Shape, axis_xy=(15, 20))), ("rib", T.rib_faces(o.Shape))):
            Gui.Selection.clearSelection()
            for n in faces:
                Gui.Selection.addSelection(doc.Name, o.Name, f"Face{n}")
            Gui.runCommand("FFC_Label" + lab.capitalize())
    folder = os.path.join(OUT, "trainset")
    model = os.path.join(folder, "model.npz")
    labeled = os.path.join(OUT, "Part0.labeled.step")
    shown = []
    saved = (messages.ask_folder, messages.ask_save, messages.info)
    old_model = prefs.model_setting()
    try:
        messages.ask_folder = lambda *a, **k: folder
        messages.info = lambda title, text: shown.append((title, text))
        Gui.Selection.clearSelection()
        Gui.runCommand("FFC_ExportTrainingSet")
        names = sorted(os.listdir(folder))
        check(len([n for n in names if n.endswith(".features.json")]) == 4 and
              len([n for n in names if n.endswith(".step")]) == 4, "FFC_ExportTrainingSet writes 4 STEP + map pairs")
        messages.ask_save = lambda *a, **k: model
        t0 = time.monotonic()
        Gui.runCommand("FFC_Train")
        result["train_s"] = round(time.monotonic() - t0, 2)
        check(os.path.isfile(model), "FFC_Train writes the model (ffc train via QProcess)")
        check(prefs.model_setting() == model, "the trained model becomes the model in use")
        messages.ask_save = lambda *a, **k: labeled
        Gui.Selection.clearSelection()
        Gui.Selection.addSelection(doc.Name, "Part0")
        Gui.runCommand("FFC_ExportLabeledStep")
        check(os.path.isfile(labeled) and len(Part.read(labeled).Faces) == len(doc.Part0.Shape.Faces),
              "FFC_ExportLabeledStep writes the labelled STEP")
        result["messages"] = shown
    finally:
        messages.ask_folder, messages.ask_save, messages.info = saved
        prefs.set_model(old_model)


def run():
    import Part

    Gui.activateWorkbench("FFCWorkbench")
    check(Gui.activeWorkbench().name() == "FFCWorkbench", "FFC workbench activates")
    from ffc_workbench import labels as L, testparts as T

    part = os.environ.get("FFC_GUI_PART")
    if part:  # a given part and feature map (ffc-features/1): classify each feature on its own
        step = part
        fmap = json.load(open(os.environ["FFC_GUI_FEATURES"]))
        picks = [[int(n[4:]) for n in f["faces"]] for f in fmap["features"]]
    else:  # a part made here: boss + rib selected together, split into two features by adjacency
        step = os.path.join(OUT, "bracket.step")
        T.plate_with_boss_and_rib().exportStep(step)
        picks = None
    doc = FreeCAD.newDocument("FFCDemo")
    Part.insert(step, doc.Name)
    doc.recompute()
    obj = doc.Objects[0]
    obj_name = obj.Name
    shape = obj.Shape
    if picks is None:
        boss, rib = T.boss_faces(shape), T.rib_faces(shape)
        check(len(boss) == 2 and len(rib) == 5, "test part has the expected boss and rib faces")
        picks = [boss + rib]
    view = Gui.ActiveDocument.ActiveView
    view.viewIsometric()
    Gui.SendMsgToActiveView("ViewFit")
    pump(0.3)
    t0 = time.monotonic()
    for faces in picks:
        Gui.Selection.clearSelection()
        for n in faces:
            Gui.Selection.addSelection(doc.Name, obj.Name, f"Face{n}")
        check(Gui.isCommandActive("FFC_ClassifySelection"), "FFC_ClassifySelection is active with faces selected")
        Gui.runCommand("FFC_ClassifySelection")
        pump(0.2)
    result["classify_s"] = round(time.monotonic() - t0, 2)
    pump(0.3)
    stored = L.stored_labels(obj)
    result["FFCLabels"] = list(getattr(obj, "FFCLabels", []) or [])
    selected = sorted({n for faces in picks for n in faces})
    check(sorted(stored) == selected, "FFCLabels holds every selected face")
    from ffc_workbench.selection import connected_groups

    for faces in picks:
        for g in connected_groups(shape, faces):
            check(len(set(stored[n] for n in g)) == 1, f"feature {g} has one label")
    dc = list(obj.ViewObject.DiffuseColor)
    check(len(dc) == len(shape.Faces), "DiffuseColor has one entry per face")
    for n, lab in stored.items():
        want = L.colour_for(lab)
        check(all(abs(a - b) < 2e-3 for a, b in zip(dc[n - 1][:3], want)), f"Face{n} coloured as {lab}")
    base = obj.ViewObject.ShapeColor
    unl = [i for i in range(1, len(dc) + 1) if i not in stored]
    check(all(all(abs(a - b) < 2e-3 for a, b in zip(dc[i - 1][:3], base[:3])) for i in unl),
          "unlabelled faces keep the shape colour")
    check(doc.UndoNames.count("FFC classify") == len(picks), "one undo transaction 'FFC classify' per run")
    Gui.runCommand("FFC_ShowLegend")
    mw = Gui.getMainWindow()
    for dock in mw.findChildren(QtGui.QDockWidget):
        if dock.objectName() in ("Report view", "Python console") or dock.windowTitle() == "Report view":
            dock.setVisible(dock.windowTitle() == "Report view" or dock.objectName() == "Report view")
    view.viewIsometric()
    Gui.SendMsgToActiveView("ViewFit")
    pump(1.0)
    view.saveImage(SHOT, 1200, 900, "White")
    check(os.path.getsize(SHOT) > 0, "3D view screenshot written")
    # the X screen (includes the OpenGL view, which QWidget.grab leaves blank)
    QtGui.QApplication.primaryScreen().grabWindow(mw.winId()).save(SHOT_WIN)
    if not part:
        # manual labelling commands on the same object (training data), each one undo step
        rib = T.rib_faces(shape)
        Gui.Selection.clearSelection()
        for n in rib:
            Gui.Selection.addSelection(doc.Name, obj.Name, f"Face{n}")
        Gui.runCommand("FFC_LabelOther")
        check(all(L.stored_labels(obj)[n] == "other" for n in rib), "FFC_LabelOther relabels the faces")
        dcx = list(obj.ViewObject.DiffuseColor)
        check(all(abs(dcx[n - 1][0] - L.colour_for("other")[0]) < 2e-3 for n in rib), "relabelled faces recoloured")
        Gui.runCommand("Std_Undo")
        pump(0.2)
        check(L.stored_labels(obj) == stored, "undo restores the classified labels")
        dcu = list(obj.ViewObject.DiffuseColor)
        check(all(all(abs(a - b) < 2e-3 for a, b in zip(x[:3], y[:3])) for x, y in zip(dc, dcu)),
              "undo restores the class colours")
        Gui.Selection.clearSelection()
        Gui.Selection.addSelection(doc.Name, obj.Name, f"Face{rib[0]}")
        Gui.runCommand("FFC_ClearLabels")
        check(rib[0] not in L.stored_labels(obj), "FFC_ClearLabels removes the selected face's label")
        doc.undo()
        check(L.stored_labels(obj) == stored, "undo restores the cleared label")
        Gui.runCommand("FFC_CheckLabels")
        L.apply_colours(obj)
        dc = list(obj.ViewObject.DiffuseColor)
    if not part:
        # failures inside the GUI: a CLI that hangs (QProcess time limit) and a missing CLI give a
        # message, leave labels and undo history unchanged, and never block FreeCAD
        hang = os.path.join(OUT, "hanging-ffc-stub.sh")  # a deliberately broken stand-in
        with open(hang, "w") as fh:
            fh.write("#!/bin/sh\nsleep 60 &\necho $! > \"$0.child\"\nsleep 60\nwait\n")
        os.chmod(hang, 0o755)
        params = FreeCAD.ParamGet("User parameter:BaseApp/Preferences/Mod/FFC")
        saved_env = os.environ.get("FFC_EXECUTABLE")
        labels_now, undo_now = list(obj.FFCLabels), list(doc.UndoNames)
        try:
            params.SetInt("ClassifyTimeout", 5)
            for exe, what in ((hang, "hanging"), (os.path.join(OUT, "no-such-ffc"), "missing")):
                os.environ["FFC_EXECUTABLE"] = exe
                Gui.Selection.clearSelection()
                for n in T.boss_faces(shape):
                    Gui.Selection.addSelection(doc.Name, obj.Name, f"Face{n}")
                t1 = time.monotonic()
                Gui.runCommand("FFC_ClassifySelection")
                took = time.monotonic() - t1
                result[f"{what}_cli_s"] = round(took, 2)
                check(took < 30, f"a {what} CLI returns control ({took:.1f} s)")
                check(list(obj.FFCLabels) == labels_now, f"a {what} CLI leaves the labels unchanged")
                check(list(doc.UndoNames) == undo_now, f"a {what} CLI leaves no undo step (aborted)")
                if what == "hanging":
                    pump(0.5)
                    child = open(hang + ".child").read().strip()
                    alive = os.path.exists(f"/proc/{child}") and "Z" not in open(f"/proc/{child}/stat").read().split()[2]
                    check(not alive, "the hanging CLI's child process was stopped too")
        finally:
            params.RemInt("ClassifyTimeout")
            if saved_env is None:
                os.environ.pop("FFC_EXECUTABLE", None)
            else:
                os.environ["FFC_EXECUTABLE"] = saved_env
            Gui.Selection.clearSelection()
    # save, close, reopen: labels and colours come back
    fcstd = os.path.join(OUT, "classified.FCStd")
    doc.saveAs(fcstd)
    FreeCAD.closeDocument(doc.Name)
    pump(0.3)
    doc2 = FreeCAD.openDocument(fcstd)
    pump(0.3)
    obj2 = doc2.getObject(obj_name)
    check(list(obj2.FFCLabels) == result["FFCLabels"], "FFCLabels survive save and reopen")
    dc2 = list(obj2.ViewObject.DiffuseColor)
    check(len(dc2) == len(dc) and all(all(abs(a - b) < 2e-3 for a, b in zip(x[:3], y[:3]))
                                      for x, y in zip(dc, dc2)), "face colours survive save and reopen")
    if not part:
        training_commands(T, L)


QtCore.QTimer.singleShot(0, lambda: run_and_exit(run, OUT, result))
