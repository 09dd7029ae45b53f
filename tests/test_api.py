"""The Python API: build123d shapes and face objects, mesh files, training with a new class."""

from __future__ import annotations

import json
import shutil
import struct
from pathlib import Path

import numpy as np
import pytest

import ffc_cad
from ffc_cad.errors import InputError
from ffc_cad.featuremap import load_feature_map

SAMPLES = Path(__file__).resolve().parents[1] / "samples"


def _boss_part():
    from build123d import Align, Box, Cylinder, Pos

    plate = Box(90, 70, 10)
    boss = Pos(0, 0, 5) * Cylinder(10, 20, align=(Align.CENTER, Align.CENTER, Align.MIN))
    hole = Pos(0, 0, 5) * Cylinder(5, 20, align=(Align.CENTER, Align.CENTER, Align.MIN))
    return plate + boss - hole


def test_build123d_shape_with_face_objects():
    part = _boss_part()
    boss_faces = [f for f in part.faces() if f.center().Z > 5.01]
    assert len(boss_faces) >= 2
    by_objects = ffc_cad.classify(part, {"boss-1": boss_faces})
    # the same faces named as FaceN numbers give the same result
    from ffc_cad.cad.reader import part_from_object

    cad = part_from_object(part)
    nums = sorted(i for i, f in enumerate(cad.faces, start=1) if any(f.IsSame(b.wrapped) for b in boss_faces))
    by_numbers = ffc_cad.classify(cad, {"boss-1": nums})
    assert by_objects.features[0].faces == [f"Face{n}" for n in nums]
    assert by_objects.to_dict()["features"][0]["votes"] == by_numbers.to_dict()["features"][0]["votes"]
    assert by_objects.labels()["boss-1"] in by_objects.model["classes"]


def test_cadquery_style_objects_are_accepted():
    # cadquery cannot share this venv (it needs OCP < 8); its Workplane exposes .vals() of objects with .wrapped,
    # which is all the API relies on.
    part = _boss_part()

    class Workplane:
        def __init__(self, shapes):
            self._shapes = shapes

        def vals(self):
            return self._shapes

    wp = Workplane([part])
    faces = [f for f in part.faces() if f.center().Z > 5.01]
    report = ffc_cad.classify(wp, {"b": faces})
    assert report.features[0].n_vertices > 100


def test_foreign_face_object_is_refused():
    from build123d import Box

    part = _boss_part()
    with pytest.raises(InputError, match="not a face of the part"):
        ffc_cad.classify(part, {"x": [Box(1, 1, 1).faces()[0]]})


def _write_stl(path: Path, vertices: np.ndarray, triangles: np.ndarray) -> None:
    tri = vertices[triangles]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    with path.open("wb") as fh:
        fh.write(b"\0" * 80 + struct.pack("<I", len(tri)))
        rec = np.zeros(len(tri), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
        rec["n"], rec["v"] = normals, tri
        fh.write(rec.tobytes())


def test_mesh_file_input_matches_step_input(tmp_path):
    from ffc_cad.cad.reader import load_part
    from ffc_cad.cad.tessellate import tessellate_faces

    fmap = load_feature_map(SAMPLES / "bracket.features.json")
    cad = load_part(fmap.part_path())
    feat = fmap.features[0]
    mesh = tessellate_faces(cad, list(feat.faces), ffc_cad.load_model().params_.target_edge_mm)
    stl = tmp_path / "feature.stl"
    _write_stl(stl, mesh.vertices, mesh.triangles)
    from_mesh = ffc_cad.classify(stl)
    from_step = ffc_cad.classify(cad, fmap)
    assert from_mesh.features[0].id == "mesh" and from_mesh.features[0].faces == []
    assert from_mesh.labels()["mesh"] == from_step.labels()[feat.id]


def test_new_class_needs_only_labelled_samples(tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    for fmap_path in SAMPLES.glob("*.features.json"):
        d = json.loads(fmap_path.read_text())
        for f in d["features"]:
            if f["label"] == "other":
                f["label"] = "pad"  # a class the bundled model has never heard of
        (data / fmap_path.name).write_text(json.dumps(d))
        shutil.copy(fmap_path.parent / d["part"], data / d["part"])
    model = tmp_path / "m.npz"
    from ffc_cad.params import Params

    # K_N = 1: with 2 "pad" samples among 9, a larger K would outvote them by design
    clf = ffc_cad.train(data, params=Params(k_neighbors=1), out=model, workers=1)
    assert list(clf.classes_) == ["boss", "pad", "rib"]
    loaded = ffc_cad.load_model(model)
    assert list(loaded.classes_) == ["boss", "pad", "rib"]
    report = ffc_cad.classify(SAMPLES / "bracket.step", SAMPLES / "bracket.features.json", model=model)
    # a training feature is its own nearest neighbour: the training set is classified back correctly
    assert report.labels()["dome-1"] == "pad"
    assert report.labels()["boss-1"] == "boss"
