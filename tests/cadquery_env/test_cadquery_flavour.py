"""ffc-cad inside a CadQuery 2.8 environment (OCP 7.9, no build123d).

Runs only in the venv that ``make test-cq`` builds (``pip install cadquery==2.8.0`` then
``pip install -e '.[cadquery,test]'``); the main (build123d) run does not collect this folder.
"""

from __future__ import annotations

import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest

cq = pytest.importorskip("cadquery", reason="needs the CadQuery venv: make test-cq")

import ffc_cad  # noqa: E402
from ffc_cad.cad.labels import read_face_labels  # noqa: E402
from ffc_cad.classes import colour_for  # noqa: E402
from ffc_cad.native import cq_assembly, face_labels  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
PLATE_TOP = 5.0


def _installed(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def test_install_kept_cadquerys_ocp_and_brought_no_build123d():
    assert _installed("cadquery").startswith("2.8.")
    assert _installed("cadquery-ocp").startswith("7.9.")
    assert _installed("cadquery-ocp-novtk") is None  # never both OCP wheels
    assert _installed("build123d") is None
    from ffc_cad.cad.occt import OCP_MAJOR

    assert OCP_MAJOR == 7
    assert Path(ffc_cad.__file__).resolve().is_relative_to(REPO)  # the editable install of this checkout


def _part() -> cq.Workplane:
    """A 120 x 80 x 10 plate, a hollow cylindrical boss at x = -30 and a 4 mm rib along +x."""
    plate = cq.Workplane("XY").box(120, 80, 10)
    top = cq.Workplane("XY").workplane(offset=PLATE_TOP)
    boss = top.center(-30, 0).circle(10).extrude(20)
    hole = top.center(-30, 0).circle(5).extrude(20)
    rib = top.center(25, 0).rect(50, 4).extrude(15)
    return plate.union(boss).union(rib).cut(hole)


def _faces_above_plate(part: cq.Workplane, x: tuple[float, float], y: tuple[float, float]) -> list:
    out = []
    for face in part.faces().vals():
        c = face.Center()
        if c.z > PLATE_TOP + 0.01 and x[0] <= c.x <= x[1] and y[0] <= c.y <= y[1]:
            out.append(face)
    return out


@pytest.fixture(scope="module")
def classified(tmp_path_factory):
    part = _part()
    boss = _faces_above_plate(part, (-41, -19), (-11, 11))
    rib = _faces_above_plate(part, (-1, 51), (-3, 3))
    assert (len(boss), len(rib)) == (3, 5)  # outer wall, top ring, bore; two sides, two ends, top
    out = tmp_path_factory.mktemp("cq") / "ours.step"
    report = ffc_cad.classify(part, {"boss-1": boss, "rib-1": rib}, out_step=out)
    return part, report, out


def test_workplane_boss_and_rib_are_classified(classified):
    _, report, _ = classified
    assert report.labels() == {"boss-1": "boss", "rib-1": "rib"}
    assert all(f.n_vertices > 500 for f in report.features)  # a real dense mesh, not a stub


def test_cadquery_shape_gives_the_same_faces_as_its_workplane(classified):
    part, report, _ = classified
    by_shape = ffc_cad.classify(part.val(), {f.id: f.faces for f in report.features})
    assert by_shape.labels() == report.labels()


def test_assembly_export_reads_back_like_our_step(classified, tmp_path):
    part, report, ours = classified
    assy = cq_assembly(part, report, name="bracket")
    assert isinstance(assy, cq.Assembly)
    theirs = tmp_path / "cq.step"
    assy.export(str(theirs))  # CadQuery's own STEP writer

    want = face_labels(report)
    assert len(want) == 8
    ours_back, theirs_back = read_face_labels(ours), read_face_labels(theirs)
    for back in (ours_back, theirs_back):
        assert sorted(back) == sorted(want)
        for n, (name, rgb) in want.items():
            assert back[n].name == name
            assert back[n].rgb == pytest.approx(rgb, abs=1 / 255)
    assert {n: a.name for n, a in theirs_back.items()} == {n: a.name for n, a in ours_back.items()}
    for n in want:
        assert theirs_back[n].rgb == pytest.approx(ours_back[n].rgb, abs=1e-6)
    assert want[min(want)][1] == colour_for("boss")  # Face7 is the boss's first face: the class colour


def test_ffc_synth_names_the_extra_it_needs(tmp_path):
    out = tmp_path / "data"
    proc = subprocess.run([sys.executable, "-m", "ffc_cad", "synth", str(out), "--count", "1"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip() == "error: ffc synth needs build123d: pip install 'ffc-cad[synth]'"
    assert "Traceback" not in proc.stderr and not out.exists()


def test_assembly_of_a_step_path_labels_the_same_faces(classified, tmp_path):
    _, report, ours = classified  # FaceN of our labelled STEP are those of the part it was written from
    out = tmp_path / "from-path.step"
    cq_assembly(str(ours), report).export(str(out))
    assert {n: a.name for n, a in read_face_labels(out).items()} == {n: v[0] for n, v in face_labels(report).items()}
