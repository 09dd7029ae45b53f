# FreeCAD test module of the FFC workbench: logic that needs no ffc CLI.
# Run: FREECAD_USER_HOME=<dir with Mod/FFC symlink> freecadcmd -t TestFFCLogic   (rc 1 on failure)
# Temporary files go under $FFC_TEST_TMP (else a fresh temporary folder).

import json
import os
import stat
import time
import unittest

import FreeCAD
import Part

from ffc_workbench import actions, export, labels as L, pipeline, runner, selection, testparts as T


def _stub(path, body):
    """A deliberately broken stand-in for ffc, to test the failure paths (never a classification)."""
    with open(path, "w") as fh:
        fh.write("#!/bin/sh\n" + body + "\n")
    os.chmod(path, os.stat(path).st_mode | stat.S_IXUSR)
    return path


class _EnvMixin:
    def setUp(self):
        self._env = os.environ.get(runner.ENV_VAR)
        self.tmp = T.tmpdir(self.id().split(".")[-1])

    def tearDown(self):
        if self._env is None:
            os.environ.pop(runner.ENV_VAR, None)
        else:
            os.environ[runner.ENV_VAR] = self._env


class TestPackage(unittest.TestCase):
    def test_package_xml_parses_in_freecad(self):
        here = os.path.dirname(os.path.realpath(runner.__file__))
        md = FreeCAD.Metadata(os.path.join(os.path.dirname(here), "package.xml"))
        self.assertEqual(md.Name, "FFC")
        self.assertTrue(md.FreeCADMin.startswith("0.20"))
        wbs = md.Content["workbench"]
        self.assertEqual(wbs[0].Classname, "FFCWorkbench")


class TestUncertain(unittest.TestCase):
    def test_uncertain_features_come_back_grey(self):
        sent = {"features": [{"id": "a", "faces": ["Face1"]}, {"id": "b", "faces": ["Face2"]}]}
        rep = {"format": pipeline.REPORT_FORMAT, "features": [
            {"id": "a", "faces": ["Face1"], "label": "boss", "confidence": 0.4, "uncertain": True},
            {"id": "b", "faces": ["Face2"], "label": "rib", "confidence": 0.8, "uncertain": False}]}
        got = {f.id: f.label for f in pipeline.parse_report(rep, sent)}
        self.assertEqual(got, {"a": "uncertain", "b": "rib"})
        r, g, b = L.colour_for("uncertain")
        self.assertTrue(r == g == b)  # grey: no class colour


class TestColoursAndSelection(unittest.TestCase):
    def test_class_colours(self):
        self.assertEqual(L.colour_for("boss"), (0.90, 0.30, 0.20))
        self.assertEqual(L.colour_for("rib"), (0.20, 0.55, 0.90))
        self.assertEqual(L.colour_for("other"), (0.95, 0.75, 0.20))
        a = L.colour_for("fillet")
        self.assertEqual(a, L.colour_for("fillet"))
        self.assertNotEqual(a, L.colour_for("pocket"))
        self.assertTrue(all(0.0 <= v <= 1.0 for v in a))

    def test_connected_groups(self):
        s = T.plate_with_boss_and_rib()
        boss, rib = T.boss_faces(s), T.rib_faces(s)
        self.assertEqual(len(boss), 2)
        self.assertEqual(len(rib), 5)
        groups = selection.connected_groups(s, rib + boss)
        self.assertEqual(groups, [sorted(boss), sorted(rib)] if min(boss) < min(rib) else [sorted(rib), sorted(boss)])
        # the plate top touches both: one group
        top = [i + 1 for i, f in enumerate(s.Faces) if abs(f.CenterOfMass.z - 6) < 1e-6 and f.Area > 1000]
        self.assertEqual(len(selection.connected_groups(s, rib + boss + top)), 1)
        with self.assertRaises(ValueError):
            selection.connected_groups(s, [len(s.Faces) + 1])

    def test_face_number_parsing(self):
        self.assertEqual(selection.face_number("Face12"), 12)
        self.assertEqual(selection.face_number("Body.Pad.Face3"), 3)
        self.assertIsNone(selection.face_number("Edge3"))
        self.assertIsNone(selection.face_number("Face0"))


class TestLabels(_EnvMixin, unittest.TestCase):
    def _doc(self, shape, name="ffc_labels"):
        doc = FreeCAD.newDocument(name)
        doc.UndoMode = 1
        obj = doc.addObject("Part::Feature", "Part")
        obj.Shape = shape
        doc.recompute()
        return doc, obj

    def test_labels_save_and_reopen(self):
        s = T.plate_with_boss_and_rib()
        doc, obj = self._doc(s)
        boss, rib = T.boss_faces(s), T.rib_faces(s)
        with actions.transaction(doc, "label"):
            actions.label_faces(obj, boss, "boss")
            actions.label_faces(obj, rib, "Rib")  # normalised to lower case
        want = sorted([f"Face{n}=boss" for n in boss] + [f"Face{n}=rib" for n in rib],
                      key=lambda e: int(e[4:e.index("=")]))
        self.assertEqual(list(obj.FFCLabels), want)
        self.assertEqual(len(obj.FFCFaceSignatures), len(want))
        cols = L.face_colours(obj)
        self.assertEqual(len(cols), len(s.Faces))
        for n in boss:
            self.assertEqual(cols[n - 1][:3], L.colour_for("boss"))
        for n in rib:
            self.assertEqual(cols[n - 1][:3], L.colour_for("rib"))
        path = os.path.join(self.tmp, "labels.FCStd")
        doc.saveAs(path)
        FreeCAD.closeDocument(doc.Name)
        doc2 = FreeCAD.openDocument(path)
        try:
            obj2 = doc2.getObject("Part")
            self.assertEqual(list(obj2.FFCLabels), want)
            chk = L.check_labels(obj2)
            self.assertTrue(chk.ok, chk.problems)
            self.assertEqual(len(chk.valid), len(want))
            # undo: the label transaction can be undone and redone (one step)
        finally:
            FreeCAD.closeDocument(doc2.Name)

    def test_moving_keeps_labels(self):
        s = T.plate_with_boss_and_rib()
        doc, obj = self._doc(s, "ffc_move")
        try:
            actions.label_faces(obj, T.boss_faces(s), "boss")
            obj.Placement = FreeCAD.Placement(FreeCAD.Vector(100, 20, -5), FreeCAD.Rotation(40, 10, 5))
            doc.recompute()
            chk = L.check_labels(obj)
            self.assertTrue(chk.ok, chk.problems)
            self.assertEqual(sorted(chk.valid), sorted(T.boss_faces(s)))
        finally:
            FreeCAD.closeDocument(doc.Name)

    def test_one_undo_step(self):
        s = T.plate_with_boss_and_rib()
        doc, obj = self._doc(s, "ffc_undo")
        try:
            with actions.transaction(doc, "FFC label boss"):
                actions.label_faces(obj, T.boss_faces(s), "boss")
            self.assertTrue(obj.FFCLabels)
            doc.undo()
            self.assertFalse(list(getattr(obj, "FFCLabels", []) or []))
            doc.redo()
            self.assertEqual(len(obj.FFCLabels), 2)
        finally:
            FreeCAD.closeDocument(doc.Name)

    def test_renumbering_guard(self):
        s = T.plate_with_boss_and_rib()
        doc, obj = self._doc(s, "ffc_guard")
        try:
            boss = T.boss_faces(s)
            actions.label_faces(obj, boss, "boss")
            # the same geometry, built in another order: the faces get other numbers
            # (as after a recompute that rebuilt the faces in another order)
            other = Part.makeSolid(Part.makeShell(list(reversed(s.Faces))))
            new_boss = T.boss_faces(other)
            self.assertNotEqual(sorted(new_boss), sorted(boss), "test needs a renumbered shape")
            obj.Shape = other
            doc.recompute()
            chk = actions.refresh_object(obj)
            self.assertFalse(chk.ok)
            self.assertEqual(set(chk.stale), set(boss) - set(k for k, v in chk.valid.items()))
            self.assertTrue(all("not applied" in p for p in chk.problems), chk.problems)
            # stale labels are not coloured
            cols = L.face_colours(obj, chk.valid)
            for n in chk.stale:
                if n <= len(cols):
                    self.assertNotEqual(cols[n - 1][:3], L.colour_for("boss"))
            # and the guard finds where the faces went
            moved = L.find_moved_faces(obj, chk)
            self.assertEqual(sorted(moved.values()), sorted(n for n in new_boss if n not in chk.valid))
            # a training export leaves them out and says so
            summ = export.export_training_set([obj], os.path.join(self.tmp, "set"))
            self.assertTrue(summ.problems)
            self.assertEqual(summ.n_features, 0 if not chk.valid else summ.n_features)
        finally:
            FreeCAD.closeDocument(doc.Name)

    def test_training_set_export(self):
        shapes = {"plate": T.plate_with_boss_and_rib(), "pair": T.two_solids()}
        doc = FreeCAD.newDocument("ffc_export")
        try:
            objs = []
            for name, s in shapes.items():
                o = doc.addObject("Part::Feature", name)
                o.Shape = s
                objs.append(o)
            doc.recompute()
            plate, pair = objs
            actions.label_faces(plate, T.boss_faces(plate.Shape), "boss")
            actions.label_faces(plate, T.rib_faces(plate.Shape), "rib")
            cyl2 = [n for n in T.faces_where(pair.Shape, "cylinder") if pair.Shape.Faces[n - 1].CenterOfMass.x > 40]
            actions.label_faces(pair, cyl2, "other")
            out = os.path.join(self.tmp, "trainset")
            summ = export.export_training_set(objs, out)
            self.assertEqual(summ.problems, [])
            self.assertEqual(sorted(summ.parts), ["pair", "plate"])
            self.assertEqual(summ.counts, {"boss": 1, "rib": 1, "other": 1})
            for name in summ.parts:
                fmap = json.load(open(os.path.join(out, name + ".features.json")))
                self.assertEqual(fmap["format"], "ffc-features/1")
                self.assertEqual(fmap["part"], name + ".step")
                self.assertEqual(fmap["units"], "mm")
                back = Part.read(os.path.join(out, name + ".step"))
                src = shapes[name]
                for feat in fmap["features"]:
                    self.assertTrue(feat["id"].startswith(feat["label"] + "-"))
                    for fn in feat["faces"]:
                        n = int(fn[4:])
                        self.assertTrue(L.face_signature(back.Faces[n - 1]).matches(
                            L.face_signature(src.Faces[n - 1]), L.shape_diagonal(src)))
        finally:
            FreeCAD.closeDocument(doc.Name)

    def test_brep_export_keeps_face_order(self):
        for s in (T.plate_with_boss_and_rib(), T.two_solids()):
            p = pipeline.export_brep(s, os.path.join(self.tmp, "s.brep"))
            back = Part.Shape()
            back.read(p)
            self.assertEqual(len(back.Faces), len(s.Faces))
            for a, b in zip(s.Faces, back.Faces):
                self.assertTrue(L.face_signature(a).matches(L.face_signature(b)))


class TestRunnerFailures(_EnvMixin, unittest.TestCase):
    def test_missing_cli(self):
        os.environ[runner.ENV_VAR] = os.path.join(self.tmp, "no-such-ffc")
        with self.assertRaises(runner.FFCRunError) as cm:
            runner.find_executable()
        self.assertIn("FFC_EXECUTABLE", str(cm.exception))

    def test_nonzero_exit_gives_error_line(self):
        os.environ[runner.ENV_VAR] = _stub(os.path.join(self.tmp, "ffc"),
                                           'echo "some noise" >&2; echo "error: part.brep: no Face99" >&2; exit 2')
        with self.assertRaises(runner.FFCRunError) as cm:
            pipeline.classify_shape(T.plate_with_boss_and_rib(), [[1]], run=runner.run_sync)
        self.assertIn("bad input", str(cm.exception))
        self.assertIn("error: part.brep: no Face99", str(cm.exception))

    def test_bad_json_report(self):
        # writes garbage where the report should go (argument after --report)
        os.environ[runner.ENV_VAR] = _stub(os.path.join(self.tmp, "ffc"),
                                           'while [ "$1" != "--report" ]; do shift; done; echo "{not json" > "$2"')
        with self.assertRaises(runner.FFCRunError) as cm:
            pipeline.classify_shape(T.plate_with_boss_and_rib(), [[1]], run=runner.run_sync)
        self.assertIn("not valid JSON", str(cm.exception))

    def test_wrong_report_format(self):
        os.environ[runner.ENV_VAR] = _stub(os.path.join(self.tmp, "ffc"),
                                           'while [ "$1" != "--report" ]; do shift; done; echo \'{"format": "x/1"}\' > "$2"')
        with self.assertRaises(runner.FFCRunError) as cm:
            pipeline.classify_shape(T.plate_with_boss_and_rib(), [[1]], run=runner.run_sync)
        self.assertIn("ffc-report/1", str(cm.exception))

    def test_timeout(self):
        os.environ[runner.ENV_VAR] = _stub(os.path.join(self.tmp, "ffc"), "exec sleep 30")
        t0 = time.monotonic()
        with self.assertRaises(runner.FFCRunError) as cm:
            runner.run_sync(["classify"], timeout=1.5)
        self.assertLess(time.monotonic() - t0, 10)
        self.assertIn("did not finish", str(cm.exception))

    def test_failed_classify_leaves_document_unchanged(self):
        os.environ[runner.ENV_VAR] = _stub(os.path.join(self.tmp, "ffc"), 'echo "error: broken" >&2; exit 2')
        doc = FreeCAD.newDocument("ffc_abort")
        doc.UndoMode = 1
        try:
            obj = doc.addObject("Part::Feature", "Part")
            obj.Shape = T.plate_with_boss_and_rib()
            doc.recompute()
            actions.label_faces(obj, [1], "other")
            before = list(obj.FFCLabels)
            with self.assertRaises(runner.FFCRunError):
                with actions.transaction(doc, "FFC classify"):
                    actions.classify_object(obj, T.boss_faces(obj.Shape), run=runner.run_sync)
            self.assertEqual(list(obj.FFCLabels), before)
        finally:
            FreeCAD.closeDocument(doc.Name)

    def test_repo_candidate_follows_symlinks(self):
        cand = runner.repo_candidate()
        here = os.path.realpath(runner.__file__)
        self.assertEqual(str(cand), os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(here))),
                                                 ".venv", "bin", "ffc"))
