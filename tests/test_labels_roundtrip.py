"""ffc_cad.cad.labels: STEP face names and colours written with XCAF and read back as FaceN."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from build123d import Align, Box, BuildPart, Cylinder, Hole, Locations, Pos, Sphere, export_step

from ffc_cad.cad.labels import FaceAttributes, read_face_labels, write_labeled_step
from ffc_cad.cad.reader import face_table, load_part, part_from_object
from ffc_cad.errors import InputError, OutputError

LABELS = {
    2: ("ffc:boss:boss-1", (0.2, 0.5, 0.9)),
    5: ("ffc:rib:rib-1", (1.0, 0.0, 0.25)),
    7: ("ffc:other:other-1", (0.123, 0.456, 0.789)),
}


def part_step(tmp_path: Path) -> Path:
    with BuildPart() as bp:
        Box(40, 40, 5)
        with Locations((0, 0, 2.5)):
            Cylinder(6, 10, align=(Align.CENTER, Align.CENTER, Align.MIN))
        with Locations((0, 0, 12.5)):
            Hole(2, 5)
    path = tmp_path / "part.step"
    assert export_step(bp.part + Pos(15, 15, 2.5) * Sphere(3), str(path))
    return path


def test_round_trip_names_colours_and_numbering(tmp_path: Path) -> None:
    part = load_part(part_step(tmp_path))
    out = tmp_path / "labelled.step"
    write_labeled_step(part, LABELS, out)
    got = read_face_labels(out)
    assert sorted(got) == sorted(LABELS)  # unlabelled faces read back with nothing
    for n, (name, rgb) in LABELS.items():
        assert isinstance(got[n], FaceAttributes)
        assert got[n].name == name
        assert np.allclose(got[n].rgb, rgb, atol=1 / 255)
    # the re-read file numbers its faces exactly as the original did
    again = face_table(load_part(out))
    original = face_table(part)
    assert [r["surface"] for r in again] == [r["surface"] for r in original]
    assert np.allclose([r["area_mm2"] for r in again], [r["area_mm2"] for r in original], rtol=1e-6)
    assert np.allclose([r["centre_mm"] for r in again], [r["centre_mm"] for r in original], atol=1e-5)


def test_colours_are_stored_as_srgb(tmp_path: Path) -> None:
    out = tmp_path / "labelled.step"
    write_labeled_step(part_from_object(Box(1, 2, 3)), {1: ("ffc:boss:b", (0.123, 0.456, 0.789))}, out)
    text = out.read_text()
    (rgb,) = re.findall(r"COLOUR_RGB\('[^']*',([^)]*)\)", text)
    assert np.allclose([float(x) for x in rgb.split(",")], [0.123, 0.456, 0.789], atol=1e-6)
    assert "ADVANCED_FACE('ffc:boss:b'" in text  # the name is in the file, not only in memory


def test_unlabelled_face_has_no_name_and_statics_restored(tmp_path: Path) -> None:
    from OCP.Interface import Interface_Static

    part = part_from_object(Box(1, 2, 3))
    before = Interface_Static.IVal_s("write.stepcaf.subshapes.name")
    write_labeled_step(part, {3: ("only-three", (0, 1, 0))}, tmp_path / "one.step")
    assert Interface_Static.IVal_s("write.stepcaf.subshapes.name") == before
    got = read_face_labels(tmp_path / "one.step")
    assert list(got) == [3]  # faces 1, 2, 4, 5, 6 carry no name and no colour
    assert got[3].name == "only-three"
    assert np.allclose(got[3].rgb, (0, 1, 0), atol=1e-6)


def test_plain_step_has_no_labels(tmp_path: Path) -> None:
    assert read_face_labels(part_step(tmp_path)) == {}


def test_write_is_atomic_and_validates(tmp_path: Path) -> None:
    part = part_from_object(Box(1, 1, 1))
    out = tmp_path / "x.step"
    bad = [{7: ("a", (0, 0, 0))}, {1: ("", (0, 0, 0))}, {1: ("a", (0, 2, 0))}, {1: ("a", (0, 0))}, {1: "a"}]
    for labels in bad:
        with pytest.raises(InputError) as info:
            write_labeled_step(part, labels, out)
        assert str(out) in str(info.value)
    with pytest.raises(OutputError):
        write_labeled_step(part, {1: ("a", (0, 0, 0))}, tmp_path / "no-such-dir" / "x.step")
    assert list(tmp_path.iterdir()) == []  # nothing half-written, no temporary left


def test_read_errors_name_the_file(tmp_path: Path) -> None:
    missing = tmp_path / "missing.step"
    junk = tmp_path / "junk.step"
    junk.write_text("not a step file\n")
    for path in (missing, junk):
        with pytest.raises(InputError) as info:
            read_face_labels(path)
        assert str(path) in str(info.value)


def test_labels_keep_stdout_clean(tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    part = part_from_object(Box(1, 1, 1))
    capfd.readouterr()
    write_labeled_step(part, {1: ("a", (0.5, 0.5, 0.5))}, tmp_path / "a.step")
    read_face_labels(tmp_path / "a.step")
    assert capfd.readouterr().out == ""


def test_located_root_shape_round_trips(tmp_path):
    """FreeCAD hands over shapes that carry a location; their faces must still take names."""
    from OCP.gp import gp_Trsf, gp_Vec
    from OCP.TopLoc import TopLoc_Location

    from ffc_cad.cad.reader import CadPart, face_table, load_part

    samples = Path(__file__).resolve().parents[1] / "samples"
    part = load_part(samples / "bracket.step")
    trsf = gp_Trsf()
    trsf.SetTranslation(gp_Vec(10, -5, 3))
    moved = CadPart.from_shape(part.shape.Moved(TopLoc_Location(trsf)))
    out = tmp_path / "moved.step"
    write_labeled_step(moved, {1: ("ffc:other:d", (0.95, 0.75, 0.2)), 12: ("ffc:boss:b", (0.9, 0.3, 0.2))}, out)
    attrs = read_face_labels(out)
    assert {n: a.name for n, a in attrs.items()} == {1: "ffc:other:d", 12: "ffc:boss:b"}
    before, after = face_table(moved), face_table(load_part(out))
    assert len(before) == len(after)
    for a, b in zip(before, after):
        assert a["surface"] == b["surface"] and abs(a["area_mm2"] - b["area_mm2"]) < 1e-6
        assert max(abs(u - v) for u, v in zip(a["centre_mm"], b["centre_mm"])) < 1e-6
