"""The hand-labelled real-part development set (benchmarks/realparts): every map is a valid ground truth.

Each map must load, point at an existing STEP file in ../shared/realparts or in the repository's
benchmarks/realparts/extra (listed in its MANIFEST.tsv), name only faces the part has (in ffc_cad's FaceN
numbering), give no face to two features, and use only the labels boss, rib, other. Maps of ../shared
parts are skipped when ../shared is absent (a fresh clone); maps of extra/ parts never are.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ffc_cad.cad.reader import load_part, map_faces
from ffc_cad.errors import InputError
from ffc_cad.featuremap import load_feature_map

DEVSET = Path(__file__).resolve().parents[1] / "benchmarks" / "realparts"
EXTRA = DEVSET / "extra"
MAPS = sorted(DEVSET.glob("*.features.json"))
LABELS = {"boss", "rib", "other"}


def _n_faces(path: Path) -> int:
    """Faces of the part in FaceN order; a surface model (no solid) is numbered the same way."""
    try:
        return load_part(path).n_faces
    except InputError as exc:
        if "no solid" not in str(exc):
            raise
        from ffc_cad.cad.reader import _read_step  # the surface model the reader does not (yet) accept

        return len(map_faces(_read_step(path)))


def test_devset_has_maps():
    assert len(MAPS) >= 12, "the development set covers at least 12 parts"


@pytest.mark.parametrize("map_path", MAPS, ids=[m.name.removesuffix(".features.json") for m in MAPS])
def test_map_is_valid_ground_truth(map_path: Path, request: pytest.FixtureRequest):
    fmap = load_feature_map(map_path)  # validates format, ids, FaceN names, no face in two features
    part = fmap.part_path().resolve()
    if part.parent == EXTRA.resolve():  # in the repository: never skipped
        manifest = (EXTRA / "MANIFEST.tsv").read_text(encoding="utf-8").splitlines()
        assert part.name in {line.split("\t")[0] for line in manifest[1:]}, f"{part.name} not in MANIFEST.tsv"
    else:
        realparts_dir = request.getfixturevalue("realparts_dir")  # skips without ../shared
        assert part.parent == realparts_dir.resolve(), f"{map_path.name}: part must be in ../shared/realparts"
    assert part.is_file(), f"{map_path.name}: {part} missing"
    assert fmap.labelled and {f.label for f in fmap.features} <= LABELS
    owner: dict[int, str] = {}
    for feat in fmap.features:
        for n in feat.faces:
            assert n not in owner, f"Face{n} in {owner.get(n)} and {feat.id}"
            owner[n] = feat.id
    n_faces = _n_faces(part)
    assert max(owner) <= n_faces, f"{map_path.name} names Face{max(owner)}, the part has {n_faces} faces"
    fmap.validate_faces(n_faces)
    # the extra keys (kind, note) are ignored by the loader, not a reason to drop faces
    raw = json.loads(map_path.read_text(encoding="utf-8"))
    assert [len(f["faces"]) for f in raw["features"]] == [len(f.faces) for f in fmap.features]


def test_extra_parts_are_labelled():
    """Every STEP file stored in extra/ is listed in MANIFEST.tsv and has a map."""
    manifest = (EXTRA / "MANIFEST.tsv").read_text(encoding="utf-8").splitlines()
    assert manifest[0].split("\t")[:4] == ["file", "repo", "path", "commit"]
    listed = {line.split("\t")[0] for line in manifest[1:]}
    stored = {p.name for p in EXTRA.glob("*.st*p")}
    assert stored and stored == listed
    mapped = {load_feature_map(m).part_path().resolve().name for m in MAPS
              if load_feature_map(m).part_path().resolve().parent == EXTRA.resolve()}
    assert mapped == stored


@pytest.mark.parametrize("map_path", MAPS, ids=[m.name.removesuffix(".features.json") for m in MAPS])
def test_map_has_small_render(map_path: Path):
    png = DEVSET / "renders" / (map_path.name.removesuffix(".features.json") + ".png")
    assert png.is_file(), f"render {png.name} missing (run benchmarks/realparts/render_all.py)"
    assert png.stat().st_size <= 200_000
