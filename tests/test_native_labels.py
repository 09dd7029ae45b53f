"""Labels as build123d attributes (this venv); the CadQuery assembly is tested in tests/cadquery_env."""

from __future__ import annotations

import sys

import pytest
from build123d import Align, Box, Color, Cylinder, Face, Pos

import ffc_cad
from ffc_cad.cad.labels import read_face_labels
from ffc_cad.classes import colour_for
from ffc_cad.extras import MissingExtra
from ffc_cad.native import build123d_faces, cq_assembly, face_labels


@pytest.fixture(scope="module")
def classified(tmp_path_factory):
    part = Box(90, 70, 10) + Pos(0, 0, 5) * Cylinder(10, 20, align=(Align.CENTER, Align.CENTER, Align.MIN))
    boss = [f for f in part.faces() if f.center().Z > 5.01]
    out = tmp_path_factory.mktemp("native") / "ours.step"
    report = ffc_cad.classify(part, {"boss-1": boss}, out_step=out)
    return part, boss, report, out


def test_build123d_faces_carry_label_and_colour(classified):
    part, boss, report, out = classified
    assert report.labels() == {"boss-1": "boss"}
    faces = build123d_faces(part, report)
    assert len(faces) == len(boss) == 2  # the cylinder wall and its top disc
    assert all(isinstance(f, Face) for f in faces)
    for face in faces:
        assert face.label == "ffc:boss:boss-1"
        assert isinstance(face.color, Color)
        assert tuple(face.color)[:3] == pytest.approx(colour_for("boss"), abs=1e-6)
        assert sum(face.wrapped.IsSame(b.wrapped) for b in boss) == 1  # the part's own face
    # the same names and colours as the STEP file ffc-cad wrote, face for face
    back = read_face_labels(out)
    assert {n: (a.name, pytest.approx(a.rgb, abs=1 / 255)) for n, a in back.items()} == face_labels(report)


def test_report_naming_a_face_the_part_lacks_is_refused(classified):
    from ffc_cad.errors import InputError

    _, _, report, _ = classified
    with pytest.raises(InputError, match="has only 6 faces"):
        build123d_faces(Box(1, 1, 1), report)


def test_cq_assembly_without_cadquery_names_the_extra(classified, monkeypatch):
    part, _, report, _ = classified
    monkeypatch.setitem(sys.modules, "cadquery", None)  # as when it is not installed (it is not, here)
    with pytest.raises(MissingExtra, match=r"^a CadQuery assembly needs cadquery: pip install 'ffc-cad\[cadquery\]'$"):
        cq_assembly(part, report)
