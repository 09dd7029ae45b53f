"""Tests of the synthetic labelled-part generator (ffc_cad.synth)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
from OCP.BRepCheck import BRepCheck_Analyzer

from ffc_cad.cad.reader import load_part
from ffc_cad.errors import InputError, OutputError
from ffc_cad.featuremap import Feature, load_feature_map, save_feature_map
from ffc_cad.synth import Family, FeatureKind, Label, generate_dataset
from ffc_cad.synth import dataset as ds
from ffc_cad.synth.bosses import BOSS_KINDS, build_boss
from ffc_cad.synth.attempt import feature_envelopes
from ffc_cad.synth.history import HistoryError
from ffc_cad.synth.labels import Envelope, check_labels
from ffc_cad.synth.others import OTHER_KINDS, build_other
from ffc_cad.synth.ribs import RIB_KINDS, build_gusset, build_rib
from ffc_cad.synth.shapes import SiteInfo
from ffc_cad.synth.types import KIND_LABEL
from ffc_cad.synth.worker import Worker


def _envelopes(out: Path, seed: int) -> list[tuple[dict, dict[str, Envelope]]]:
    man = json.loads((out / "manifest.json").read_text())
    result = []
    for i, rec in enumerate(man["records"]):
        built = ds.make_part(rec["family"], seed, i, rec["requested"], rec["attempt"])
        result.append((rec, feature_envelopes(built)))
    return result


@pytest.fixture(scope="module")
def small_set(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int, ds.DatasetSummary]:
    out = tmp_path_factory.mktemp("synth")
    seed = 21
    summary = generate_dataset(out, len(Family), seed, gallery=True)
    return out, seed, summary


@pytest.fixture(scope="module")
def small_set_envelopes(small_set: tuple[Path, int, ds.DatasetSummary]) -> list[tuple[dict, dict[str, Envelope]]]:
    out, seed, _ = small_set
    return _envelopes(out, seed)


@pytest.mark.parametrize("kind", BOSS_KINDS + RIB_KINDS + OTHER_KINDS)
def test_every_feature_kind_builds(kind: FeatureKind) -> None:
    built = 0
    for seed in range(5):
        rng = np.random.default_rng(seed)
        site = SiteInfo(space=45.0, embed=4.0, thickness=10.0)
        label = KIND_LABEL[kind]
        spec = (build_boss if label is Label.BOSS else build_rib if label is Label.RIB else build_other)(kind, rng, site)
        if spec is None:
            continue
        assert spec.solid.is_valid and len(spec.solid.solids()) == 1, (kind, seed)
        assert spec.half_length + spec.radius <= site.space + 1e-6, (kind, seed, spec.params)
        built += 1
    assert built >= 3, kind


def test_gusset_builds() -> None:
    for seed in range(4):
        spec = build_gusset(np.random.default_rng(seed), 80.0, 90.0, 10.0, 8.0)
        assert spec is not None and spec.solid.is_valid and len(spec.solid.solids()) == 1


@pytest.mark.parametrize("family", list(Family))
def test_every_family_builds_a_valid_labelled_solid(family: Family) -> None:
    for seed in (0, 1, 2):
        for attempt in range(ds.MAX_ATTEMPTS):
            try:
                part = ds.make_part(family, seed, 0, None, attempt)
                break
            except HistoryError:
                continue
        else:
            pytest.fail(f"{family.value} seed {seed}: every attempt failed")
        assert BRepCheck_Analyzer(part.labelled.shape).IsValid()
        owners = set(part.labelled.owner)
        assert 0 in owners  # base faces exist
        assert owners - {0} == set(range(1, len(part.features) + 1))  # every feature kept faces


def test_written_files_and_summary(small_set: tuple[Path, int, ds.DatasetSummary]) -> None:
    out, _, summary = small_set
    assert summary.parts == len(Family)
    assert sorted(p.name for p in out.glob("part_*.step")) == [f"part_{i:04d}.step" for i in range(1, len(Family) + 1)]
    total = 0
    fams = set()
    for rec in summary.records:
        fmap = load_feature_map(out / rec.features)
        assert fmap.part == rec.step and fmap.part_path().is_file()
        fmap.validate_faces(load_part(fmap.part_path()).n_faces)
        assert set(rec.params) == {f.id for f in fmap.features}
        assert fmap.labelled and {f.label for f in fmap.features} <= {"boss", "rib", "other"}
        total += len(fmap.features)
        fams.add(rec.family)
    assert fams == {f.value for f in Family}  # one part per family covers every family
    assert sum(summary.features.values()) == total
    assert summary.seconds_per_part > 0
    assert summary.gallery and Path(summary.gallery).stat().st_size > 10_000


def test_labels_pass_the_geometric_check(small_set: tuple[Path, int, ds.DatasetSummary],
                                        small_set_envelopes: list[tuple[dict, dict[str, Envelope]]]) -> None:
    out, _, _ = small_set
    for rec, envs in small_set_envelopes:
        problems = check_labels(out / rec["step"], out / rec["features"], envs)
        assert problems == [], (rec["step"], rec["kinds"], problems)


def test_geometric_check_catches_a_wrong_label(small_set: tuple[Path, int, ds.DatasetSummary],
                                               small_set_envelopes: list[tuple[dict, dict[str, Envelope]]],
                                               tmp_path: Path) -> None:
    out, _, _ = small_set
    rec, envs = small_set_envelopes[1]
    fmap = load_feature_map(out / rec["features"])
    used = {n for f in fmap.features for n in f.faces}
    n_faces = load_part(out / rec["step"]).n_faces
    base_face = next(n for n in range(1, n_faces + 1) if n not in used)
    f0 = fmap.features[0]
    fmap.features[0] = Feature(f0.id, f0.faces + (base_face,), f0.label)
    bad = tmp_path / "bad.features.json"
    fmap.part = str((out / rec["step"]).resolve())
    save_feature_map(fmap, bad)
    problems = check_labels(out / rec["step"], bad, envs)
    assert any(f"Face{base_face} " in p for p in problems), problems


def test_same_seed_same_files(tmp_path: Path) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    generate_dataset(a, 2, 5, families=["plate", "bracket"])  # in a helper process
    generate_dataset(b, 2, 5, families=["plate", "bracket"], isolate=False)  # in this one
    for name in ("part_0001.features.json", "part_0002.features.json", "part_0001.step", "part_0002.step",
                 "manifest.json"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    c = tmp_path / "c"
    generate_dataset(c, 1, 6, families=["plate", "bracket"], isolate=False)
    assert (a / "part_0001.step").read_bytes() != (c / "part_0001.step").read_bytes()


def test_preset_gives_the_requested_counts(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    for preset, (targets, parts) in ds.PRESET_TARGETS.items():
        plan = ds.plan_parts(parts, 3, list(Family), preset)
        assert len(plan) == parts
        got = {lab: sum(labels.count(lab) for _, labels in plan) for lab in Label}
        assert got == targets
    assert ds.PRESET_TARGETS[ds.Preset.PAPER_LIKE][0] == {Label.BOSS: 75, Label.RIB: 87, Label.OTHER: 23}
    assert sum(ds.PRESET_TARGETS[ds.Preset.LARGE][0].values()) >= 600
    # a real (scaled-down) run: the counts written are exactly the requested ones
    small = {ds.Preset.PAPER_LIKE: ({Label.BOSS: 4, Label.RIB: 5, Label.OTHER: 2}, 3)}
    monkeypatch.setattr(ds, "PRESET_TARGETS", small)
    summary = generate_dataset(tmp_path, None, 4, preset="paper-like", isolate=False)
    assert summary.parts == 3
    assert summary.features == {"boss": 4, "rib": 5, "other": 2}


def test_cached_set_is_drawn_again_when_the_generator_changed(tmp_path: Path,
                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    """A benchmark's cached set is reused while its stamp is the generator's, drawn again (over its own
    earlier output, stamp included) when it is not, and never mixed with the old files."""
    small = {ds.Preset.PAPER_LIKE: ({Label.BOSS: 1, Label.RIB: 1, Label.OTHER: 1}, 2)}
    monkeypatch.setattr(ds, "PRESET_TARGETS", small)
    out = ds.cached_dataset(tmp_path / "set", 4, "paper-like")
    stamp = out / "generator.sha256"
    assert stamp.read_text() == ds.generator_fingerprint()
    step = out / "part_0001.step"
    first = step.read_bytes()
    step.write_bytes(b"marker")  # reused as is: the marker stays
    assert ds.cached_dataset(out, 4, "paper-like") == out and step.read_bytes() == b"marker"
    stamp.write_text("an older generator")
    ds.cached_dataset(out, 4, "paper-like")
    assert step.read_bytes() == first  # drawn again, with the same seed, by today's generator
    assert stamp.read_text() == ds.generator_fingerprint()
    assert sorted(p.name for p in out.iterdir()) == sorted(
        ["generator.sha256", "manifest.json"] + [f"part_000{i}.{x}" for i in (1, 2) for x in ("step", "features.json")])


@pytest.mark.parametrize("count", [0, -3, 2.5, "3", True])
def test_bad_count(tmp_path: Path, count: object) -> None:
    with pytest.raises(InputError, match="count"):
        generate_dataset(tmp_path, count, 1)  # type: ignore[arg-type]


def test_bad_family_lists_known_ones(tmp_path: Path) -> None:
    with pytest.raises(InputError) as err:
        generate_dataset(tmp_path, 1, 1, families=["plate", "teapot"])
    msg = str(err.value)
    assert "teapot" in msg and all(f.value in msg for f in Family)


def test_bad_preset_and_seed(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="paper-like"):
        generate_dataset(tmp_path, 1, 1, preset="huge")
    with pytest.raises(InputError, match="seed"):
        generate_dataset(tmp_path, 1, -1)
    with pytest.raises(InputError, match="count"):
        generate_dataset(tmp_path, None, 1)


def test_unwritable_output(tmp_path: Path) -> None:
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(OutputError):
        generate_dataset(f, 1, 1)
    with pytest.raises(OutputError):
        generate_dataset(f / "sub", 1, 1)
    if os.geteuid() != 0:
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        try:
            with pytest.raises(OutputError):
                generate_dataset(ro, 1, 1)
        finally:
            ro.chmod(0o700)


def test_worker_reports_failures_and_keeps_serving(tmp_path: Path) -> None:
    worker = Worker()
    try:
        status, info = worker.run(Family.PLATE, 1, 0, 0, None, False, tmp_path / "missing" / "dir", "part_0001")
        assert status in ("failed", "output-error") and info["error"]
        # some attempts fail in the kernel or the STEP round trip (then the dataset retries): the worker
        # still serves the next one
        for attempt in range(ds.MAX_ATTEMPTS):
            status, info = worker.run(Family.PLATE, 1, 0, attempt, None, False, tmp_path, "part_0001")
            if status == "ok":
                break
            assert status == "failed" and info["error"]
        assert status == "ok" and (tmp_path / "part_0001.step").is_file()
    finally:
        worker.close()


def test_a_killed_attempt_leaves_no_temporary_file(tmp_path: Path) -> None:
    # a helper process killed while writing a part (kernel crash or hang) cannot delete its temporary file;
    # the next attempt must not leave it beside the dataset (a reader globbing *.step would take it)
    from ffc_cad.synth import dataset as ds
    from ffc_cad.synth.types import Family

    class KilledOnce:
        calls = 0

        def run(self, *args):  # noqa: ANN002, ANN201
            self.calls += 1
            if self.calls == 1:
                (tmp_path / ".part_0001.step.x1y2z3.step").write_text("half a STEP file")
                (tmp_path / ".part_0001.features.json.q9.json").write_text("{")
                return "failed", {"error": "the geometry kernel crashed or hung"}
            return "ok", {"labels": {"boss": 1}, "missing": [], "kinds": {}}

    worker = KilledOnce()
    info = ds._build_and_write(worker, Family.PLATE, 1, 0, None, last=False, out=tmp_path, stem="part_0001")
    assert info["attempt"] == 1 and worker.calls == 2
    assert list(tmp_path.iterdir()) == []


def test_a_scaled_part_is_the_same_design_and_its_labels_pass(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # the scale factor is drawn last: the same draws with and without it give the same faces, each face's
    # area times the factor squared, and the scaled part's labels pass the geometric check (whose
    # envelopes and fillet allowance are scaled with it)
    from ffc_cad.cad.reader import map_faces
    from ffc_cad.cad.tessellate import face_area
    from ffc_cad.synth import assemble
    from ffc_cad.synth.attempt import label_problems, write_part

    def areas(shape) -> np.ndarray:  # noqa: ANN001 - a TopoDS_Shape
        return np.array([face_area(f) for f in map_faces(shape)])

    built = {}
    for p in (0.0, 1.0):
        monkeypatch.setattr(assemble, "P_SCALED", p)
        for attempt in range(ds.MAX_ATTEMPTS):
            try:
                built[p] = ds.make_part(Family.PLATE, 3, 0, None, attempt)
                break
            except HistoryError:
                continue
    plain, scaled = built[0.0], built[1.0]
    s = scaled.scale
    assert plain.scale == 1.0 and assemble.SCALE_RANGE[0] <= s <= assemble.SCALE_RANGE[1]
    assert plain.labelled.owner == scaled.labelled.owner
    np.testing.assert_allclose(areas(scaled.labelled.shape), s ** 2 * areas(plain.labelled.shape), rtol=1e-6)
    write_part(scaled, tmp_path, "scaled")
    assert label_problems(scaled, tmp_path, "scaled") == []
    fmap = json.loads((tmp_path / "scaled.features.json").read_text())
    assert fmap["features"]


@pytest.mark.skipif(not os.uname().sysname == "Linux", reason="PR_SET_PDEATHSIG is Linux's")
def test_the_helper_dies_with_a_killed_parent(tmp_path: Path) -> None:
    # a parent killed while its helper is busy building a part must not leave the helper running: a hung
    # kernel attempt would spin on a core for ever. The parent waits for a first answer (the helper has
    # imported and serves), starts a second attempt (seconds of building) and is killed during it.
    import signal
    import subprocess
    import sys
    import time

    script = (
        "import time\n"
        "from ffc_cad.synth.worker import Worker, _encode\n"
        "from ffc_cad.synth.types import Family\n"
        "w = Worker()\n"
        f"w.run(Family.PLATE, 1, 0, 0, None, False, {str(tmp_path / 'first')!r}, 'p')\n"
        f"w.proc.stdin.write(_encode((Family.HOUSING, 1, 0, 0, None, False, {str(tmp_path)!r}, 'p')) + '\\n')\n"
        "w.proc.stdin.flush()\n"
        "print(w.proc.pid, flush=True)\n"
        "time.sleep(120)\n"
    )
    parent = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        helper = int(parent.stdout.readline())
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait()
        deadline = time.monotonic() + 1.0  # the attempt itself takes several seconds
        while time.monotonic() < deadline:
            try:
                state = Path(f"/proc/{helper}/stat").read_text().split(") ")[1][0]
            except (FileNotFoundError, ProcessLookupError):
                break
            if state in "ZX":  # killed; init reaps it later
                break
            time.sleep(0.05)
        else:
            os.kill(helper, signal.SIGKILL)
            pytest.fail("the helper outlived its killed parent")
        assert not (tmp_path / "p.step").exists()  # killed before it wrote the part
    finally:
        if parent.poll() is None:
            parent.kill()
