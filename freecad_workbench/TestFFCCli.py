# FreeCAD test module of the FFC workbench against the real ffc CLI (out of process).
# Run: FFC_EXECUTABLE=/path/to/ffc FREECAD_USER_HOME=<dir with Mod/FFC> freecadcmd -t TestFFCCli
# Every test skips (with the reason) when no ffc CLI is found. Temporary files: $FFC_TEST_TMP.
# FFC_TEST_TRAIN=1 adds the training round trip (export -> ffc train -> classify --model).
# FFC_MODEL=<model.npz> classifies with that model instead of the one bundled with ffc.

import json
import os
import unittest

import FreeCAD
import Part

from ffc_workbench import actions, export, labels as L, pipeline, runner, testparts as T


def _cli():
    try:
        return runner.find_executable()
    except runner.FFCRunError as exc:
        raise unittest.SkipTest(f"no ffc CLI: {exc}")


def _sync(args, timeout):
    return runner.run_sync(args, timeout)


class TestFaceParity(unittest.TestCase):
    """FaceN parity: FreeCAD's Shape.Faces[i] is `ffc faces` Face{i+1} (area, centre, surface type)."""

    def setUp(self):
        _cli()
        self.tmp = T.tmpdir(self.id().split(".")[-1])

    def _compare(self, shape, path, what):
        rows = pipeline.face_table(path, run=_sync)
        self.assertEqual(len(rows), len(shape.Faces), f"{what}: face count")
        diag = L.shape_diagonal(shape)
        for i, (face, row) in enumerate(zip(shape.Faces, rows)):
            self.assertEqual(row["name"], f"Face{i + 1}")
            mine = L.face_signature(face)
            theirs = L.FaceSignature(row["surface"], float(row["area_mm2"]), tuple(row["centre_mm"]))
            self.assertAlmostEqual(mine.area, theirs.area, delta=1e-6 * max(1.0, mine.area),
                                   msg=f"{what} Face{i + 1} area")
            for a, b in zip(mine.centre, theirs.centre):
                self.assertAlmostEqual(a, b, delta=1e-6 * max(1.0, diag), msg=f"{what} Face{i + 1} centre")
            self.assertEqual(mine.surface, theirs.surface, f"{what} Face{i + 1} surface type")

    def _check(self, shape, stem):
        step = os.path.join(self.tmp, stem + ".step")
        brep = os.path.join(self.tmp, stem + ".brep")
        shape.exportStep(step)
        pipeline.export_brep(shape, brep)
        # the BREP the workbench sends, against the in-memory shape
        self._compare(shape, brep, stem + ".brep")
        # the STEP file as FreeCAD reads it back, and against the shape it was written from
        back = Part.read(step)
        self._compare(back, step, stem + ".step (read back)")
        self._compare(shape, step, stem + ".step (original)")

    def test_single_solid(self):
        s = T.plate_with_boss_and_rib()
        self.assertEqual(len(s.Solids), 1)
        self._check(s, "single")

    def test_multi_solid_compound(self):
        s = T.two_solids()
        self.assertEqual(len(s.Solids), 2)
        self._check(s, "multi")

    def test_box_and_cylinder_fuse(self):
        s = Part.makeBox(10, 20, 30).fuse(Part.makeCylinder(3, 10, FreeCAD.Vector(5, 10, 30)))
        self._check(s, "fuse")

    def test_project_samples(self):
        """The project's sample parts (made with build123d): FreeCAD's Part.read vs `ffc faces`."""
        folder = os.environ.get("FFC_SAMPLES_DIR") or os.path.join(
            os.path.dirname(os.path.dirname(os.path.dirname(os.path.realpath(runner.__file__)))), "samples")
        steps = sorted(f for f in os.listdir(folder) if f.endswith(".step")) if os.path.isdir(folder) else []
        if not steps:
            self.skipTest(f"no sample STEP files in {folder}")
        for name in steps:
            path = os.path.join(folder, name)
            self._compare(Part.read(path), path, name)


class TestClassify(unittest.TestCase):
    def setUp(self):
        _cli()
        self.tmp = T.tmpdir(self.id().split(".")[-1])
        self.doc = FreeCAD.newDocument("ffc_cli")
        self.doc.UndoMode = 1
        self.obj = self.doc.addObject("Part::Feature", "Bracket")
        self.obj.Shape = T.plate_with_boss_and_rib()
        self.doc.recompute()

    def tearDown(self):
        FreeCAD.closeDocument(self.doc.Name)

    def test_classify_selection_applies_labels(self):
        boss, rib = T.boss_faces(self.obj.Shape), T.rib_faces(self.obj.Shape)
        with actions.transaction(self.doc, "FFC classify"):
            groups, result, lines = actions.classify_object(self.obj, boss + rib, run=_sync)
        self.assertEqual(groups, sorted([sorted(boss), sorted(rib)]))
        self.assertEqual(len(result.features), 2)
        for line in lines:
            FreeCAD.Console.PrintMessage("classified: " + line + "\n")
        stored = L.stored_labels(self.obj)
        self.assertEqual(sorted(stored), sorted(boss + rib))
        for f in result.features:
            self.assertTrue(f.label)
            if f.confidence is not None:
                self.assertTrue(0.0 <= f.confidence <= 1.0)
            for n in f.faces:
                self.assertEqual(stored[n], f.label)
                self.assertIn(f"Face{n}={f.label}", list(self.obj.FFCLabels))
        self.assertEqual(result.report["format"], "ffc-report/1")
        cols = L.face_colours(self.obj)
        for n, lab in stored.items():
            self.assertEqual(cols[n - 1][:3], L.colour_for(lab))
        others = [i for i in range(1, len(cols) + 1) if i not in stored]
        self.assertTrue(all(cols[i - 1][:3] == L.DEFAULT_FACE_COLOUR for i in others))
        # one undo step removes the result, redo brings it back
        self.doc.undo()
        self.assertFalse(list(getattr(self.obj, "FFCLabels", []) or []))
        self.doc.redo()
        self.assertEqual(L.stored_labels(self.obj), stored)
        # kept through save and reopen
        path = os.path.join(self.tmp, "classified.FCStd")
        labels_before = list(self.obj.FFCLabels)
        self.doc.saveAs(path)
        FreeCAD.closeDocument(self.doc.Name)
        self.doc = FreeCAD.openDocument(path)
        o2 = self.doc.getObject("Bracket")
        self.assertEqual(list(o2.FFCLabels), labels_before)
        self.assertTrue(L.check_labels(o2).ok)

    def test_feature_that_cannot_be_classified_is_listed_and_left_uncoloured(self):
        # a 1 mm cube on the plate: its faces are far too small for key points, so ffc exits 3 and
        # reports it with "label": null; the boss is classified as usual
        o = self.doc.addObject("Part::Feature", "Speck")
        o.Shape = T.plate_with_boss_and_rib().fuse(Part.makeBox(1, 1, 1, FreeCAD.Vector(50, 5, 6))).removeSplitter()
        self.doc.recompute()
        speck = [i + 1 for i, f in enumerate(o.Shape.Faces)
                 if f.BoundBox.XMin >= 50 - 1e-9 and f.BoundBox.YMax <= 6 + 1e-9 and f.BoundBox.ZMin >= 6 - 1e-9]
        self.assertEqual(len(speck), 5)
        boss = T.boss_faces(o.Shape)
        L.set_face_labels(o, {speck[0]: "rib"})  # an old label of a speck face must not survive
        warnings = []
        real_warn = actions.warn
        actions.warn = warnings.append
        try:
            groups, result, lines = actions.classify_object(o, boss + speck, run=_sync)
        finally:
            actions.warn = real_warn
        self.assertEqual(len(groups), 2)
        by_faces = {tuple(sorted(f.faces)): f for f in result.features}
        self.assertEqual(by_faces[tuple(sorted(boss))].label, "boss")
        failed = by_faces[tuple(sorted(speck))]
        self.assertIsNone(failed.label)
        self.assertIn("too small", failed.error)
        listed = [w for w in warnings if "not classified" in w]
        self.assertEqual(len(listed), 1)
        self.assertIn(failed.id, listed[0])
        self.assertIn(f"Face{speck[0]}", listed[0])
        stored = L.stored_labels(o)
        self.assertEqual(sorted(stored), sorted(boss))
        cols = L.face_colours(o)
        for n in speck:
            self.assertEqual(cols[n - 1][:3], L.DEFAULT_FACE_COLOUR)
        for n in boss:
            self.assertEqual(cols[n - 1][:3], L.colour_for("boss"))

    def test_classify_on_two_solid_compound(self):
        o = self.doc.addObject("Part::Feature", "Pair")
        o.Shape = T.two_solids()
        self.doc.recompute()
        faces = [i + 1 for i, f in enumerate(o.Shape.Faces) if f.CenterOfMass.x > 40 and f.CenterOfMass.z > 1]
        self.assertEqual(len(faces), 2)  # side and top of the free cylinder
        groups, result, _ = actions.classify_object(o, faces, run=_sync)
        self.assertEqual(groups, [sorted(faces)])
        self.assertEqual(sorted(L.stored_labels(o)), sorted(faces))
        self.assertTrue(L.check_labels(o).ok)

    def test_bad_input_is_a_message(self):
        with self.assertRaises(runner.FFCRunError) as cm:
            pipeline.classify_shape(self.obj.Shape, [[len(self.obj.Shape.Faces) + 5]], run=_sync,
                                    model=actions.model_in_use())
        msg = str(cm.exception)
        self.assertIn("bad input", msg)
        self.assertIn("error:", msg)

    def test_missing_model_is_a_message(self):
        with self.assertRaises(runner.FFCRunError) as cm:
            pipeline.classify_shape(self.obj.Shape, [T.boss_faces(self.obj.Shape)], run=_sync,
                                    model=os.path.join(self.tmp, "no-such-model.npz"))
        self.assertIn("error:", str(cm.exception))

    def test_export_labeled_step(self):
        actions.label_faces(self.obj, T.boss_faces(self.obj.Shape), "boss")
        actions.label_faces(self.obj, T.rib_faces(self.obj.Shape), "rib")
        # a moved object (its shape carries a location) keeps its labels and exports
        self.obj.Placement = FreeCAD.Placement(FreeCAD.Vector(10, -5, 3), FreeCAD.Rotation(25, 0, 0))
        self.doc.recompute()
        self.assertTrue(L.check_labels(self.obj).ok)
        out = os.path.join(self.tmp, "bracket.labeled.step")
        result, disagree = actions.export_labeled_step(self.obj, out, run=_sync)
        self.assertTrue(os.path.getsize(out) > 0)
        back = Part.read(out)
        self.assertEqual(len(back.Faces), len(self.obj.Shape.Faces))
        text = open(out, encoding="utf-8", errors="replace").read()
        for f in result.features:
            FreeCAD.Console.PrintMessage(f"labeled step: {f.id} {f.faces} -> {f.label}\n")
            # ffc names classified faces ffc:<label>:<feature id> (ffc_cad.classes.face_name_for)
            self.assertIn(f"ffc:{f.label}:{f.id}", text)
        self.assertIsInstance(disagree, list)

    @unittest.skipUnless(os.environ.get("FFC_TEST_TRAIN"), "set FFC_TEST_TRAIN=1 for the training round trip")
    def test_train_round_trip(self):
        doc = self.doc
        objs = [self.obj]
        actions.label_faces(self.obj, T.boss_faces(self.obj.Shape), "boss")
        actions.label_faces(self.obj, T.rib_faces(self.obj.Shape), "rib")
        for k, (r, h, w) in enumerate([(5, 9, 3), (6, 12, 4), (5.5, 10, 3.5)]):
            o = doc.addObject("Part::Feature", f"Var{k}")
            plate = Part.makeBox(60, 40, 6)
            boss = Part.makeCylinder(r, h, T.V(15, 20, 6))
            rib = Part.makeBox(28, w, h * 0.8, T.V(27, 20 - w / 2, 6))
            o.Shape = plate.fuse([boss, rib]).removeSplitter()
            doc.recompute()
            actions.label_faces(o, T.boss_faces(o.Shape, axis_xy=(15, 20)), "boss")
            actions.label_faces(o, [n for n in T.rib_faces(o.Shape)], "rib")
            objs.append(o)
        folder = os.path.join(self.tmp, "set")
        summ = export.export_training_set(objs, folder)
        self.assertEqual(summ.problems, [])
        model = os.path.join(self.tmp, "model.npz")
        pipeline.train(folder, model, run=_sync)
        self.assertTrue(os.path.getsize(model) > 0)
        res = pipeline.classify_shape(self.obj.Shape, [T.boss_faces(self.obj.Shape)], model=model, run=_sync)
        self.assertIn(res.features[0].label, ("boss", "rib"))
