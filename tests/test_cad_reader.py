"""ffc_cad.cad.reader: STEP/BREP reading, units, FaceN stability, face_table, part_from_object, errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from build123d import Box, Cylinder, Pos, Sphere, export_step
from OCP.BRepTools import BRepTools
from OCP.Interface import Interface_Static
from OCP.STEPControl import STEPControl_AsIs, STEPControl_Controller, STEPControl_Writer

from ffc_cad.cad.reader import CadPart, face_table, load_part, part_from_object
from ffc_cad.errors import InputError


def write_step(shapes: list, path: Path, unit: str = "MM") -> Path:
    """Write each shape as its own STEP root, lengths in ``unit``."""
    STEPControl_Controller.Init_s()
    old = Interface_Static.CVal_s("write.step.unit")
    assert Interface_Static.SetCVal_s("write.step.unit", unit)
    try:
        writer = STEPControl_Writer()
        for s in shapes:
            writer.Transfer(getattr(s, "wrapped", s), STEPControl_AsIs)
        writer.Write(str(path))
    finally:
        Interface_Static.SetCVal_s("write.step.unit", old)
    return path


def holed_block():
    return Box(10, 20, 30) - Cylinder(3, 40)


def rows_close(a: list[dict], b: list[dict], tol: float = 1e-5) -> bool:
    if len(a) != len(b) or [r["surface"] for r in a] != [r["surface"] for r in b]:
        return False
    area_a, area_b = np.array([r["area_mm2"] for r in a]), np.array([r["area_mm2"] for r in b])
    cen_a, cen_b = np.array([r["centre_mm"] for r in a]), np.array([r["centre_mm"] for r in b])
    return bool(np.allclose(area_a, area_b, rtol=tol) and np.allclose(cen_a, cen_b, atol=tol * 100))


def test_inch_step_reads_in_mm(tmp_path: Path) -> None:
    path = write_step([holed_block()], tmp_path / "inch.step", unit="INCH")
    text = path.read_text()
    assert "INCH" in text and "0.3937007874" in text  # the file really is in inches (20 mm = 0.787 in)
    part = load_part(path)
    rows = face_table(part)
    centres = np.array([r["centre_mm"] for r in rows])
    assert np.allclose(centres.min(axis=0), [-5, -10, -15], atol=1e-4)
    assert np.allclose(centres.max(axis=0), [5, 10, 15], atol=1e-4)
    assert sum(r["area_mm2"] for r in rows if r["surface"] == "cylinder") == pytest.approx(2 * np.pi * 3 * 30, rel=1e-6)


def test_unit_robust_to_session_unit_left_by_others(tmp_path: Path) -> None:
    path = write_step([holed_block()], tmp_path / "inch.step", unit="INCH")
    old = Interface_Static.CVal_s("xstep.cascade.unit")
    Interface_Static.SetCVal_s("xstep.cascade.unit", "M")  # another caller's leftover
    try:
        rows = face_table(load_part(path))
    finally:
        Interface_Static.SetCVal_s("xstep.cascade.unit", old)
    assert max(r["area_mm2"] for r in rows) == pytest.approx(20 * 30, rel=1e-6)


def test_face_numbering_stable_across_reads_and_matches_build123d(tmp_path: Path) -> None:
    solid = holed_block() + Pos(0, 0, 15) * Sphere(4)
    path = tmp_path / "part.step"
    assert export_step(solid, str(path))
    first, second = face_table(load_part(path)), face_table(load_part(path))
    assert first == second  # same file: identical numbering and values
    in_memory = face_table(part_from_object(solid))
    assert rows_close(first, in_memory)
    # build123d's own face order is MapShapes order too
    b3d = [f.area for f in solid.faces()]
    assert np.allclose([r["area_mm2"] for r in first], b3d, rtol=1e-6)


def test_face_table_fields_and_types() -> None:
    rows = face_table(part_from_object(holed_block() + Pos(0, 0, 15) * Sphere(4)))
    assert [r["name"] for r in rows] == [f"Face{i}" for i in range(1, len(rows) + 1)]
    kinds = {r["surface"] for r in rows}
    assert {"plane", "cylinder", "sphere"} <= kinds
    for r in rows:
        assert r["area_mm2"] > 0 and len(r["centre_mm"]) == 3


def test_brep_round_trip(tmp_path: Path) -> None:
    solid = holed_block()
    path = tmp_path / "part.brep"
    assert BRepTools.Write_s(solid.wrapped, str(path))
    assert rows_close(face_table(load_part(path)), face_table(part_from_object(solid)), tol=1e-9)


def test_several_roots_become_compound_in_reader_order(tmp_path: Path) -> None:
    a, b = Box(1, 1, 1), Pos(10, 0, 0) * Box(2, 2, 2)
    part = load_part(write_step([a, b], tmp_path / "two.step"))
    assert part.n_solids == 2 and part.n_faces == 12
    xs = np.array([r["centre_mm"][0] for r in face_table(part)])
    assert (xs[:6] < 1).all() and (xs[6:] > 8).all()  # first root's faces first


def test_mixed_compound_numbers_solid_faces_first() -> None:
    from build123d import Compound, Rectangle

    free_face = Pos(0, 0, 50) * Rectangle(3, 3)
    part = part_from_object(Compound([free_face.faces()[0], holed_block()]))
    rows = face_table(part)
    assert rows[-1]["centre_mm"][2] == pytest.approx(50)  # the free face comes last
    assert rows_close(rows[:-1], face_table(part_from_object(holed_block())))


def test_load_part_keeps_stdout_clean(tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    path = write_step([holed_block()], tmp_path / "p.step")
    capfd.readouterr()
    load_part(path)
    assert capfd.readouterr().out == ""


def test_part_from_object_duck_types() -> None:
    solid = holed_block()
    ref = face_table(part_from_object(solid))

    class FakeCqShape:  # cadquery's Shape: .wrapped
        def __init__(self, w) -> None:
            self.wrapped = w

    class FakeWorkplane:  # cadquery's Workplane: .vals()
        def __init__(self, *objs) -> None:
            self._objs = objs

        def vals(self) -> list:
            return list(self._objs)

    assert face_table(part_from_object(solid.wrapped)) == ref
    assert face_table(part_from_object(FakeCqShape(solid.wrapped))) == ref
    assert face_table(part_from_object(FakeWorkplane(FakeCqShape(solid.wrapped)))) == ref
    two = part_from_object(FakeWorkplane(FakeCqShape(solid.wrapped), Pos(50, 0, 0) * Box(1, 1, 1)))
    assert two.n_solids == 2 and two.n_faces == len(ref) + 6
    for bad in (42, "box", FakeWorkplane(), [solid, 3]):
        with pytest.raises(InputError):
            part_from_object(bad)
    face = part_from_object(solid.faces()[0])  # a lone face is a surface model, not an error
    assert face.surface_model and face.n_solids == 0 and face.n_faces == 1
    with pytest.raises(InputError, match="neither a solid nor a face"):
        part_from_object(solid.edges()[0])


def test_face_out_of_range_raises() -> None:
    part = CadPart.from_shape(Box(1, 1, 1).wrapped)
    with pytest.raises(InputError, match="no Face7"):
        part.face(7)


def _bad_files(tmp: Path) -> dict[str, Path]:
    good = write_step([holed_block()], tmp / "good.step").read_text()
    files = {
        "missing": tmp / "missing.step",
        "empty": tmp / "empty.step",
        "truncated": tmp / "truncated.step",
        "cut at a line": tmp / "cutline.step",
        "not STEP": tmp / "text.step",
        "binary junk": tmp / "junk.stp",
        "edges only": write_step([Box(1, 1, 1).edges()[0]], tmp / "edge.step"),
        "bad brep": tmp / "bad.brep",
        "wrong suffix": tmp / "part.iges",
    }
    files["empty"].write_bytes(b"")
    files["truncated"].write_text(good[: len(good) // 2])
    lines = good.splitlines(keepends=True)
    files["cut at a line"].write_text("".join(lines[: len(lines) - 10]))
    files["not STEP"].write_text("solid cube\n  facet normal 0 0 1\nendsolid\n")
    files["binary junk"].write_bytes(bytes(range(256)) * 10)
    files["bad brep"].write_text("DBRep_DrawableShape\nnonsense\n")
    files["wrong suffix"].write_text(good)
    return files


def test_bad_inputs_raise_input_error_naming_the_file(tmp_path: Path) -> None:
    for case, path in _bad_files(tmp_path).items():
        with pytest.raises(InputError) as info:
            load_part(path)
        message = str(info.value)
        assert str(path) in message, case
        assert "\n" not in message, case


def test_bad_input_messages_say_what_is_wrong(tmp_path: Path) -> None:
    files = _bad_files(tmp_path)
    expected = {"missing": "not found", "empty": "empty", "truncated": "not a readable STEP",
                "not STEP": "not a readable STEP", "edges only": "neither a solid nor a face",
                "wrong suffix": "unsupported file type"}
    for case, text in expected.items():
        with pytest.raises(InputError, match=text):
            load_part(files[case])


@pytest.mark.parametrize("schema", ["AP203", "AP214IS", "AP242DIS"])
def test_reads_every_step_schema(tmp_path: Path, schema: str) -> None:
    STEPControl_Controller.Init_s()
    old = Interface_Static.CVal_s("write.step.schema")
    assert Interface_Static.SetCVal_s("write.step.schema", schema)
    try:
        path = write_step([holed_block()], tmp_path / f"{schema}.step")
    finally:
        Interface_Static.SetCVal_s("write.step.schema", old)
    header = path.read_text()[:2000]
    assert {"AP203": "CONFIG_CONTROL_DESIGN", "AP214IS": "AUTOMOTIVE_DESIGN", "AP242DIS": "AP242"}[schema] in header
    assert rows_close(face_table(load_part(path)), face_table(part_from_object(holed_block())))


def _loose_faces(solid) -> list:
    """The faces of ``solid`` as independent copies: no edge shared, as in a badly exported surface model."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_Copy

    return [BRepBuilderAPI_Copy(f.wrapped).Shape() for f in solid.faces()]


def _shared_edge_count(part: CadPart) -> int:
    """Edges used by two faces: edge uses over all faces minus distinct edges (manifold shells)."""
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp

    from ffc_cad.cad.reader import _ShapeMap

    distinct = _ShapeMap()
    TopExp.MapShapes_s(part.shape, TopAbs_EDGE, distinct)
    uses = 0
    for face in part.faces:
        own = _ShapeMap()
        TopExp.MapShapes_s(face, TopAbs_EDGE, own)
        uses += own.Extent()
    return uses - distinct.Extent()


def test_surface_model_open_shell_is_sewn_in_file_order(tmp_path: Path) -> None:
    block = holed_block()
    faces = _loose_faces(block)[:-1]  # leave one face out: the shell stays open
    path = write_step(faces, tmp_path / "open.step")
    part = load_part(path)
    assert part.surface_model and part.n_solids == 0 and part.n_faces == len(faces)
    # FaceN is the file's order: each face keeps its area and centre
    ref = face_table(CadPart.from_shape(write_and_read_compound(faces, tmp_path)))
    assert rows_close(face_table(part), ref)
    assert _shared_edge_count(part) > 0  # sewn: neighbours share edges (conformal meshes, convexity)


def write_and_read_compound(faces: list, tmp: Path):
    """The unsewn faces as the reader sees them (one STEP root per face, in order)."""
    from ffc_cad.cad.reader import _read_step

    return _read_step(write_step(faces, tmp / "unsewn.step"))


def test_surface_model_closed_shell_becomes_an_outward_solid(tmp_path: Path) -> None:
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    block = holed_block()
    path = write_step(_loose_faces(block), tmp_path / "closed.step")
    part = load_part(path)
    assert part.surface_model and part.n_solids == 1 and part.n_faces == len(block.faces())
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(part.shape, props)
    assert props.Mass() == pytest.approx(block.volume, rel=1e-6)  # positive: oriented outward
    assert rows_close(face_table(part), face_table(part_from_object(block)))
