"""FreeCAD GUI commands of the FFC workbench. The work itself is in :mod:`.actions`."""

from __future__ import annotations

import os
import traceback

import FreeCAD
import FreeCADGui

from ffc_workbench import actions, legend, messages, prefs
from ffc_workbench import found as F
from ffc_workbench import labels as L
from ffc_workbench.runner import FFCRunError
from ffc_workbench.selection import selected_faces

ICON_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "Resources", "icons")


def icon(name: str) -> str:
    return os.path.join(ICON_DIR, name + ".svg")


def _selection():
    return selected_faces(FreeCADGui.Selection.getSelectionEx())


def _selected_objects():
    return [s.Object for s in FreeCADGui.Selection.getSelectionEx() if hasattr(s.Object, "Shape")]


def _labelled_selection():
    """The first selected object that carries FFC labels, or None."""
    return next((o for o in _selected_objects() if L.has_labels(o)), None)


def _has_face_selection() -> bool:
    try:
        return FreeCAD.ActiveDocument is not None and bool(_selection())
    except Exception:  # noqa: BLE001
        return False


def _fail(title: str, exc: BaseException) -> None:
    if isinstance(exc, (FFCRunError, ValueError, OSError)):
        messages.error(title, str(exc))
    else:  # a bug: keep FreeCAD alive, show the message, log the traceback
        FreeCAD.Console.PrintError(traceback.format_exc())
        messages.error(title, f"{type(exc).__name__}: {exc}")


def _refresh_legend() -> None:
    try:
        legend.refresh()
    except Exception:  # noqa: BLE001
        pass


class ClassifySelection:
    def GetResources(self):
        return {"Pixmap": icon("FFC_ClassifySelection"), "MenuText": "Classify selected faces",
                "ToolTip": "Group the selected faces into connected features, classify them with ffc "
                           "(boss / rib / other) and colour them by class"}

    def IsActive(self):
        return _has_face_selection()

    def Activated(self):
        sel = _selection()
        if not sel:
            messages.warning("Classify", "Select faces of a Part object first.")
            return
        doc = sel[0][0].Document
        try:
            with actions.transaction(doc, "FFC classify"):
                for obj, faces in sel:
                    actions.classify_object(obj, faces)
        except Exception as exc:  # noqa: BLE001
            _fail("Classify", exc)
            return
        FreeCADGui.Selection.clearSelection()
        _refresh_legend()


def _shape_objects():
    """The selected objects with a shape, else the active document's only one."""
    objs = _selected_objects()
    if objs:
        return objs
    doc = FreeCAD.ActiveDocument
    cand = [o for o in (doc.Objects if doc else []) if hasattr(o, "Shape") and not o.Shape.isNull()
            and getattr(o, "Visibility", True)]
    return cand[:1] if len(cand) == 1 else []


class _Review:
    """Which proposed feature is selected: (document name, object name, index)."""

    current: tuple[str, str, int] | None = None

    @classmethod
    def select(cls, obj, index: int) -> list[int]:
        groups = F.stored_found(obj)
        if not groups:
            return []
        index %= len(groups)
        cls.current = (obj.Document.Name, obj.Name, index)
        FreeCADGui.Selection.clearSelection()
        for n in groups[index]:
            FreeCADGui.Selection.addSelection(obj.Document.Name, obj.Name, f"Face{n}")
        actions.log(f"FFC: {obj.Label}: feature {index + 1} of {len(groups)} selected "
                    f"({len(groups[index])} faces)")
        return groups[index]

    @classmethod
    def current_object(cls):
        if cls.current is None:
            return None, -1
        doc = FreeCAD.getDocument(cls.current[0]) if cls.current[0] in FreeCAD.listDocuments() else None
        obj = doc.getObject(cls.current[1]) if doc else None
        return (obj, cls.current[2]) if obj is not None else (None, -1)


class FindFeatures:
    def GetResources(self):
        return {"Pixmap": icon("FFC_FindFeatures"), "MenuText": "Find features",
                "ToolTip": "Propose the protrusions (bosses, ribs, pads...) of the selected object with ffc "
                           "extract: each proposed feature gets its own neutral colour and is selected in "
                           "turn (Next found feature), to be fixed before Classify found features"}

    def IsActive(self):
        return FreeCAD.ActiveDocument is not None and bool(_shape_objects())

    def Activated(self):
        objs = _shape_objects()
        if not objs:
            messages.warning("Find features", "Select a Part object first.")
            return
        found = {}
        try:
            with actions.transaction(objs[0].Document, "FFC find features"):
                for obj in objs:
                    found[obj.Name] = actions.find_features(obj)
        except Exception as exc:  # noqa: BLE001
            _fail("Find features", exc)
            return
        first = next((o for o in objs if found.get(o.Name)), None)
        if first is None:
            FreeCADGui.Selection.clearSelection()
            messages.info("Find features", "No protruding features found.")
            return
        _Review.select(first, 0)


class NextFoundFeature:
    def GetResources(self):
        return {"Pixmap": icon("FFC_NextFoundFeature"), "MenuText": "Next found feature",
                "ToolTip": "Select the faces of the next proposed feature (Find features)"}

    def IsActive(self):
        obj, _ = _Review.current_object()
        return obj is not None and bool(F.stored_found(obj))

    def Activated(self):
        obj, k = _Review.current_object()
        if obj is not None:
            _Review.select(obj, k + 1)


class SetFoundFeature:
    def GetResources(self):
        return {"Pixmap": icon("FFC_SetFoundFeature"), "MenuText": "Set found feature from selection",
                "ToolTip": "Replace the proposed feature under review by the selected faces (add or remove "
                           "faces with Ctrl+click first)"}

    def IsActive(self):
        obj, _ = _Review.current_object()
        return obj is not None and _has_face_selection()

    def Activated(self):
        obj, k = _Review.current_object()
        sel = [faces for o, faces in _selection() if obj is not None and o.Name == obj.Name]
        if obj is None or not sel:
            messages.warning("Set found feature", "Select faces of the object under review.")
            return
        try:
            with actions.transaction(obj.Document, "FFC set found feature"):
                groups = F.replace_group(obj, k, sel[0])
                F.apply_review_colours(obj, groups)
        except Exception as exc:  # noqa: BLE001
            _fail("Set found feature", exc)
            return
        actions.log(f"FFC: {obj.Label}: feature {k + 1} is now {', '.join('Face%d' % n for n in groups[k])}")


class ClassifyFound:
    def GetResources(self):
        return {"Pixmap": icon("FFC_ClassifyFound"), "MenuText": "Classify found features",
                "ToolTip": "Classify every proposed feature (as reviewed) with ffc and colour them by class"}

    def IsActive(self):
        return any(F.stored_found(o) for o in _shape_objects() or [_Review.current_object()[0]] if o is not None)

    def Activated(self):
        objs = [o for o in (_shape_objects() or [_Review.current_object()[0]]) if o is not None and F.stored_found(o)]
        if not objs:
            messages.warning("Classify found features", "Run Find features first.")
            return
        try:
            with actions.transaction(objs[0].Document, "FFC classify"):
                for obj in objs:
                    actions.classify_found(obj)
        except Exception as exc:  # noqa: BLE001
            _fail("Classify found features", exc)
            return
        FreeCADGui.Selection.clearSelection()
        _refresh_legend()


class LabelFaces:
    def __init__(self, label: str):
        self.label = label

    def GetResources(self):
        return {"Pixmap": icon(f"FFC_Label{self.label.capitalize()}"),
                "MenuText": f"Label selected faces: {self.label}",
                "ToolTip": f"Store the class '{self.label}' on the selected faces (training data)"}

    def IsActive(self):
        return _has_face_selection()

    def Activated(self):
        sel = _selection()
        if not sel:
            return
        doc = sel[0][0].Document
        try:
            with actions.transaction(doc, f"FFC label {self.label}"):
                for obj, faces in sel:
                    actions.label_faces(obj, faces, self.label)
                    actions.log(f"FFC: {obj.Label}: {', '.join('Face%d' % n for n in sorted(faces))} "
                                f"labelled {self.label}")
        except Exception as exc:  # noqa: BLE001
            _fail("Label", exc)
            return
        FreeCADGui.Selection.clearSelection()
        _refresh_legend()


class ClearLabels:
    def GetResources(self):
        return {"Pixmap": icon("FFC_ClearLabels"), "MenuText": "Clear labels",
                "ToolTip": "Remove the FFC labels of the selected faces (or of the whole selected objects)"}

    def IsActive(self):
        return FreeCAD.ActiveDocument is not None and bool(FreeCADGui.Selection.getSelectionEx())

    def Activated(self):
        picks = FreeCADGui.Selection.getSelectionEx()
        doc = FreeCAD.ActiveDocument
        try:
            with actions.transaction(doc, "FFC clear labels"):
                for s in picks:
                    obj = s.Object
                    if not hasattr(obj, "Shape"):
                        continue
                    faces = [n for n in (int(x[4:]) for x in s.SubElementNames
                                         if x.startswith("Face") and x[4:].isdigit())]
                    n = actions.clear_labels(obj, faces or None)
                    actions.log(f"FFC: {obj.Label}: {n} label(s) removed")
        except Exception as exc:  # noqa: BLE001
            _fail("Clear labels", exc)
            return
        _refresh_legend()


class CheckLabels:
    def GetResources(self):
        return {"Pixmap": icon("FFC_CheckLabels"), "MenuText": "Check stored labels",
                "ToolTip": "Re-check stored labels against the current faces (renumbering guard) and "
                           "recolour the valid ones"}

    def IsActive(self):
        return FreeCAD.ActiveDocument is not None

    def Activated(self):
        bad = 0
        for obj in actions.labelled_objects(FreeCAD.ActiveDocument):
            bad += len(actions.refresh_object(obj).stale)
        if bad:
            messages.warning("Check labels", f"{bad} stored label(s) no longer match their faces and "
                             "were not applied; details in the report view.")
        else:
            actions.log("FFC: all stored labels match their faces")
        _refresh_legend()


class ExportTrainingSet:
    def GetResources(self):
        return {"Pixmap": icon("FFC_ExportTrainingSet"), "MenuText": "Export training set...",
                "ToolTip": "Write the labelled objects (selected ones, else all) as STEP + feature map "
                           "(ffc-features/1) into a folder, for ffc train"}

    def IsActive(self):
        doc = FreeCAD.ActiveDocument
        return doc is not None and bool(actions.labelled_objects(doc))

    def Activated(self):
        from ffc_workbench.export import export_training_set

        doc = FreeCAD.ActiveDocument
        objs = [o for o in _selected_objects() if L.has_labels(o)] or actions.labelled_objects(doc)
        folder = messages.ask_folder("Export FFC training set to folder", prefs.get_string("LastDatasetDir"))
        if not folder:
            return
        try:
            summary = export_training_set(objs, folder)
        except Exception as exc:  # noqa: BLE001
            _fail("Export training set", exc)
            return
        prefs.set_string("LastDatasetDir", folder)
        for p in summary.problems:
            FreeCAD.Console.PrintWarning("FFC: " + p + "\n")
        counts = ", ".join(f"{k} {v}" for k, v in sorted(summary.counts.items())) or "none"
        text = (f"{len(summary.parts)} part(s), {summary.n_features} feature(s) ({counts}) written to {folder}."
                + (f"\n{len(summary.problems)} problem(s): see the report view." if summary.problems else ""))
        messages.info("Export training set", text)


class Train:
    def GetResources(self):
        return {"Pixmap": icon("FFC_Train"), "MenuText": "Train model...",
                "ToolTip": "Train a model with ffc train on an exported training set"}

    def IsActive(self):
        return True

    def Activated(self):
        from ffc_workbench import pipeline

        folder = messages.ask_folder("Training set folder (STEP + .features.json pairs)",
                                     prefs.get_string("LastDatasetDir"))
        if not folder:
            return
        out = messages.ask_save("Save the trained model as", os.path.join(folder, "model.npz"),
                                "FFC model (*.npz)")
        if not out:
            return
        if not out.lower().endswith(".npz"):
            out += ".npz"
        try:
            res = pipeline.train(folder, out, timeout=prefs.timeout_s("train"))
        except Exception as exc:  # noqa: BLE001
            _fail("Train", exc)
            return
        prefs.set_model(out)
        messages.info("Train", f"Model written in {res.elapsed_s:.0f} s: {out}\nIt is now the model in use "
                      "(FFC > Choose model to change).")


class ChooseModel:
    def GetResources(self):
        return {"Pixmap": icon("FFC_ChooseModel"), "MenuText": "Choose model...",
                "ToolTip": "Choose the model file ffc classify uses (default: the model bundled with ffc)"}

    def IsActive(self):
        return True

    def Activated(self):
        from PySide import QtGui

        current = prefs.model_setting() or "the bundled model"
        if os.environ.get("FFC_MODEL"):
            current += f"\n(overridden by the environment variable FFC_MODEL={os.environ['FFC_MODEL']})"
        box = QtGui.QMessageBox(FreeCADGui.getMainWindow())
        box.setWindowTitle("FFC - Choose model")
        box.setText(f"Model in use: {current}")
        pick = box.addButton("Choose file...", QtGui.QMessageBox.AcceptRole)
        bundled = box.addButton("Use bundled model", QtGui.QMessageBox.DestructiveRole)
        box.addButton(QtGui.QMessageBox.Cancel)
        box.exec_()
        if box.clickedButton() == bundled:
            prefs.set_model("")
            actions.log("FFC: model in use: the bundled model")
        elif box.clickedButton() == pick:
            path = messages.ask_open("FFC model file", os.path.dirname(prefs.model_setting()),
                                     "FFC model (*.npz);;All files (*)")
            if path:
                prefs.set_model(path)
                actions.log(f"FFC: model in use: {path}")


class ExportLabeledStep:
    def GetResources(self):
        return {"Pixmap": icon("FFC_ExportLabeledStep"), "MenuText": "Export labelled STEP...",
                "ToolTip": "Write the selected object as STEP with the class of each feature as face "
                           "names and colours (ffc classify --out)"}

    def IsActive(self):
        return _labelled_selection() is not None

    def Activated(self):
        obj = _labelled_selection()
        if obj is None:
            return
        out = messages.ask_save("Export labelled STEP", obj.Label + ".labeled.step", "STEP (*.step *.stp)")
        if not out:
            return
        try:
            result, disagree = actions.export_labeled_step(obj, out)
        except Exception as exc:  # noqa: BLE001
            _fail("Export labelled STEP", exc)
            return
        text = f"Written: {out} ({len(result.features)} feature(s))."
        if disagree:
            text += ("\nThe classifier disagrees with the stored labels for:\n  " + "\n  ".join(disagree)
                     + "\nThe file carries the classifier's labels.")
        messages.info("Export labelled STEP", text)


class FEMeshWithRules:
    def GetResources(self):
        return {"Pixmap": icon("FFC_FEMesh"), "MenuText": "FE mesh with rules...",
                "ToolTip": "Write the FE mesh of the selected labelled object with the feature rules "
                           "(ffc mesh: 15-degree rings on bosses, <= 3 mm on rib ridges) and show it as a "
                           "FEM mesh object"}

    def IsActive(self):
        return _labelled_selection() is not None

    def Activated(self):
        from ffc_workbench import femesh

        obj = _labelled_selection()
        if obj is None:
            return
        out = messages.ask_save("Write the FE mesh", obj.Label + ".inp", "CalculiX / Abaqus (*.inp)")
        if not out:
            return
        if not out.lower().endswith(".inp"):
            out += ".inp"
        try:
            mesh, _ = femesh.mesh_object(obj, out)
        except Exception as exc:  # noqa: BLE001
            _fail("FE mesh with rules", exc)
            return
        actions.log(f"FFC: {mesh.Label}: {mesh.FemMesh.NodeCount} nodes, {mesh.FemMesh.FaceCount} faces, "
                    f"{mesh.FemMesh.VolumeCount} volumes")


class ShowLegend:
    def GetResources(self):
        return {"Pixmap": icon("FFC_ShowLegend"), "MenuText": "Show legend",
                "ToolTip": "Show the class colours and how many faces carry each label"}

    def IsActive(self):
        return True

    def Activated(self):
        try:
            legend.show()
        except Exception as exc:  # noqa: BLE001
            _fail("Legend", exc)


COMMANDS = {
    "FFC_ClassifySelection": ClassifySelection(),
    "FFC_FindFeatures": FindFeatures(),
    "FFC_NextFoundFeature": NextFoundFeature(),
    "FFC_SetFoundFeature": SetFoundFeature(),
    "FFC_ClassifyFound": ClassifyFound(),
    "FFC_LabelBoss": LabelFaces("boss"),
    "FFC_LabelRib": LabelFaces("rib"),
    "FFC_LabelOther": LabelFaces("other"),
    "FFC_ClearLabels": ClearLabels(),
    "FFC_CheckLabels": CheckLabels(),
    "FFC_ExportTrainingSet": ExportTrainingSet(),
    "FFC_Train": Train(),
    "FFC_ChooseModel": ChooseModel(),
    "FFC_ExportLabeledStep": ExportLabeledStep(),
    "FFC_ShowLegend": ShowLegend(),
    "FFC_FEMesh": FEMeshWithRules(),
}

TOOLBAR = ["FFC_FindFeatures", "FFC_NextFoundFeature", "FFC_SetFoundFeature", "FFC_ClassifyFound",
           "FFC_ClassifySelection", "FFC_LabelBoss", "FFC_LabelRib", "FFC_LabelOther", "FFC_ClearLabels",
           "FFC_ShowLegend"]
MENU = ["FFC_FindFeatures", "FFC_NextFoundFeature", "FFC_SetFoundFeature", "FFC_ClassifyFound", "Separator",
        "FFC_ClassifySelection", "Separator", "FFC_LabelBoss", "FFC_LabelRib", "FFC_LabelOther",
        "FFC_ClearLabels", "FFC_CheckLabels", "Separator", "FFC_ExportTrainingSet", "FFC_Train",
        "FFC_ChooseModel", "Separator", "FFC_ExportLabeledStep", "FFC_FEMesh", "FFC_ShowLegend"]

_registered = False


def register() -> None:
    global _registered
    if _registered:
        return
    for name, cmd in COMMANDS.items():
        FreeCADGui.addCommand(name, cmd)
    _registered = True


class _LabelGuard:
    """Document observer: when a labelled object's shape changes (recompute) or a document is opened,
    re-check its labels and report the ones whose faces changed."""

    def slotChangedObject(self, obj, prop):
        if prop != "Shape" or getattr(obj.Document, "Restoring", False):
            return
        if hasattr(obj, "Shape") and L.has_labels(obj):
            try:
                actions.refresh_object(obj)
            except Exception:  # noqa: BLE001
                pass

    def _recolour(self, doc):
        for obj in doc.Objects:
            if hasattr(obj, "Shape") and L.LABELS_PROP in obj.PropertiesList:
                try:
                    chk = L.check_labels(obj)
                    if chk.valid:
                        L.apply_colours(obj, chk.valid)
                    else:
                        L.reset_colours(obj)
                except Exception:  # noqa: BLE001
                    pass
        _refresh_legend()

    def slotUndoDocument(self, doc):
        self._recolour(doc)

    def slotRedoDocument(self, doc):
        self._recolour(doc)

    def slotFinishRestoreDocument(self, doc):
        for obj in actions.labelled_objects(doc):
            try:
                actions.refresh_object(obj)
            except Exception:  # noqa: BLE001
                pass


_guard = None


def install_guard() -> None:
    global _guard
    if _guard is None:
        _guard = _LabelGuard()
        FreeCAD.addDocumentObserver(_guard)
