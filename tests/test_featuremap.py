"""Feature-map parsing and validation."""

from __future__ import annotations

import json

import pytest

from ffc_cad.errors import InputError
from ffc_cad.featuremap import FORMAT, load_feature_map, make_feature_map, parse_face_name, save_feature_map


def _write(tmp_path, data) -> object:
    p = tmp_path / "m.features.json"
    p.write_text(json.dumps(data) if not isinstance(data, str) else data)
    return p


def _map(features):
    return {"format": FORMAT, "part": "p.step", "units": "mm", "features": features}


def test_round_trip(tmp_path):
    fmap = make_feature_map("p.step", [("boss-1", [7, 25], "boss"), ("x", [3], None)])
    p = tmp_path / "a.features.json"
    save_feature_map(fmap, p)
    back = load_feature_map(p)
    assert [f.faces for f in back.features] == [(7, 25), (3,)]
    assert [f.label for f in back.features] == ["boss", None]
    assert back.part_path() == tmp_path / "p.step"
    assert json.loads(p.read_text())["features"][0] == {"id": "boss-1", "faces": ["Face7", "Face25"], "label": "boss"}


@pytest.mark.parametrize("name,n", [("Face1", 1), ("Face120", 120)])
def test_parse_face_name(name, n):
    assert parse_face_name(name) == n


@pytest.mark.parametrize("name", ["face1", "Face0", "Face", "Face-1", "Face01", "F1", 3])
def test_parse_face_name_rejects(name):
    with pytest.raises(ValueError):
        parse_face_name(name)


@pytest.mark.parametrize(
    "data,needle",
    [
        ("{not json", "malformed JSON"),
        ("", "empty"),
        ([], "JSON object"),
        ({"format": "x"}, "format"),
        (_map([]), "non-empty"),
        (_map([{"id": "a", "faces": []}]), "empty"),
        (_map([{"id": "a", "faces": ["Face1", "Face1"]}]), "twice"),
        (_map([{"id": "a", "faces": ["Face1"]}, {"id": "b", "faces": ["Face1"]}]), "two features"),
        (_map([{"id": "a", "faces": ["Face1"]}, {"id": "a", "faces": ["Face2"]}]), "duplicate feature id"),
        (_map([{"id": "a", "faces": ["Top"]}]), "bad face name"),
        (_map([{"id": "a", "faces": ["Face1"], "label": "Boss"}]), "lower-case"),
    ],
)
def test_bad_maps(tmp_path, data, needle):
    p = _write(tmp_path, data)
    with pytest.raises(InputError) as err:
        load_feature_map(p)
    assert needle in str(err.value)
    assert str(p) in str(err.value)


def test_unknown_face_number(tmp_path):
    p = _write(tmp_path, _map([{"id": "a", "faces": ["Face99"]}]))
    fmap = load_feature_map(p)
    with pytest.raises(InputError, match="Face99"):
        fmap.validate_faces(10)
