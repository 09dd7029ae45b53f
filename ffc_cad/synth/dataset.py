"""``generate_dataset``: write labelled synthetic parts (STEP + ffc-features/1 map) into a folder."""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from collections import Counter
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from ffc_cad.errors import InputError, OutputError
from ffc_cad.fileio import atomic_write_text
from ffc_cad.synth.assemble import BuiltPart, build_part
from ffc_cad.synth.attempt import attempt_part, part_rng
from ffc_cad.synth.outdir import prepare_output_dir
from ffc_cad.synth.types import Family, Label
from ffc_cad.synth.worker import Worker

__all__ = ["Preset", "PRESET_TARGETS", "DatasetSummary", "PartRecord", "generate_dataset", "plan_parts",
           "make_part", "part_rng", "generator_fingerprint", "cached_dataset"]

MAX_ATTEMPTS = 12  #: rebuilds of one part (new random draws) after a kernel failure or a failed check; each
#: attempt draws from its own stream (part_rng(seed, index, attempt)), so a larger limit changes no part that an
#: earlier attempt built (a lever of `ffc synth --count 22 --seed 7` needs its eighth)


class Preset(str, Enum):
    """Named dataset recipes: label totals and a default number of parts."""

    PAPER_LIKE = "paper-like"  #: 75 boss / 87 rib / 23 other over 30 parts (the paper's imbalance)
    LARGE = "large"  #: 240 / 240 / 240 over 120 parts (every family and casting kind well represented)

    @classmethod
    def parse(cls, value: "str | Preset") -> "Preset":
        if isinstance(value, Preset):
            return value
        try:
            return cls(str(value).strip().lower())
        except ValueError:
            known = ", ".join(p.value for p in cls)
            raise InputError(f"unknown preset {value!r} (known: {known})") from None


PRESET_TARGETS: dict[Preset, tuple[dict[Label, int], int]] = {
    Preset.PAPER_LIKE: ({Label.BOSS: 75, Label.RIB: 87, Label.OTHER: 23}, 30),
    Preset.LARGE: ({Label.BOSS: 240, Label.RIB: 240, Label.OTHER: 240}, 120),
}


@dataclass
class PartRecord:
    """One written part."""

    step: str
    features: str
    family: str
    labels: dict[str, int]
    seconds: float
    attempt: int = 0
    requested: list[str] | None = None
    kinds: dict[str, str] = field(default_factory=dict)
    params: dict[str, dict[str, object]] = field(default_factory=dict)


@dataclass
class DatasetSummary:
    """What ``generate_dataset`` wrote."""

    out_dir: str
    parts: int
    features: dict[str, int]
    seconds_total: float
    seconds_per_part: float
    seconds_per_feature: float
    records: list[PartRecord] = field(default_factory=list)
    gallery: str | None = None

    def to_dict(self) -> dict[str, object]:
        return {
            "out_dir": self.out_dir, "parts": self.parts, "features": dict(self.features),
            "seconds_total": round(self.seconds_total, 3), "seconds_per_part": round(self.seconds_per_part, 3),
            "seconds_per_feature": round(self.seconds_per_feature, 3), "gallery": self.gallery,
            "records": [r.__dict__ for r in self.records],
        }


def _check_args(count: int | None, seed: int, families: Iterable[str | Family] | None, preset: str | Preset | None
                ) -> tuple[int, list[Family], Preset | None]:
    pre = Preset.parse(preset) if preset is not None else None
    if count is None:
        if pre is None:
            raise InputError("count is required (number of parts) unless a preset is given")
        count = PRESET_TARGETS[pre][1]
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise InputError(f"count must be a whole number of parts >= 1, got {count!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed must be a whole number >= 0, got {seed!r}")
    fams: list[Family] = []
    if families is None:
        fams = list(Family)
    else:
        if isinstance(families, (str, Family)):
            families = [families]
        for f in families:
            try:
                fam = Family.parse(f)
            except ValueError as exc:
                raise InputError(str(exc)) from None
            if fam not in fams:
                fams.append(fam)
        if not fams:
            raise InputError(f"no family given (known: {', '.join(f.value for f in Family)})")
    if pre is not None:
        total = sum(PRESET_TARGETS[pre][0].values())
        if total / count > 10:
            raise InputError(f"preset {pre.value} has {total} features: {count} parts would need more than 10 "
                             f"features each; use at least {math.ceil(total / 10)} parts")
    return int(count), fams, pre


def plan_parts(count: int, seed: int, families: Sequence[Family], preset: Preset | None
               ) -> list[tuple[Family, list[Label] | None]]:
    """Decide each part's family and (with a preset) its requested labels, from the seed alone.

    Every family appears before any repeats (a shuffled round robin); a preset's labels are shuffled and
    dealt out in near-equal shares.
    """
    rng = np.random.default_rng(np.random.SeedSequence([int(seed) & 0xFFFFFFFF, int(seed) >> 32, 0xFA41]))
    fams: list[Family] = []
    while len(fams) < count:
        block = list(families)
        rng.shuffle(block)
        fams.extend(block)
    fams = fams[:count]
    if preset is None:
        return [(f, None) for f in fams]
    targets = PRESET_TARGETS[preset][0]
    pool = [lab for lab, n in targets.items() for _ in range(n)]
    rng.shuffle(pool)
    shares = np.array_split(np.arange(len(pool)), count)
    return [(f, [pool[i] for i in idx]) for f, idx in zip(fams, shares)]


def make_part(family: Family | str, seed: int, index: int, labels: Sequence[Label | str] | None = None,
              attempt: int = 0) -> BuiltPart:
    """Rebuild in memory the part that ``generate_dataset`` wrote (see ``manifest.json``: family, attempt,
    requested labels), e.g. to inspect or re-check it.

    Raises:
        HistoryError: this attempt's draws fail in the kernel (the dataset then moved to the next one).
    """
    want = None if labels is None else [Label(v) for v in labels]
    built = build_part(Family.parse(family), part_rng(seed, index, attempt), want)
    built.params["attempt"] = attempt
    return built


def _drop_temporaries(out: Path, stem: str) -> None:
    """Delete the temporary files of part ``stem`` that a failed attempt left in ``out``: a helper process
    killed while writing (a kernel crash or hang) cannot remove its own."""
    for name in (f"{stem}.step", f"{stem}.features.json"):
        for tmp in out.glob(f".{name}.*"):
            tmp.unlink(missing_ok=True)


def _build_and_write(worker: "Worker | None", family: Family, seed: int, index: int, want: list[Label] | None,
                     last: bool, out: Path, stem: str) -> dict[str, object]:
    """Build and write one part, moving to the next attempt's draws when the kernel fails or crashes,
    when the STEP does not re-read to the same faces, when the written labels fail the independent
    geometric check, or (last part of a preset) when requests did not fit.

    Returns:
        {"labels": per-label counts, "missing": labels not placed, "kinds": id -> kind, "attempt": n}.

    Raises:
        RuntimeError: every attempt failed.
    """
    attempts = MAX_ATTEMPTS * (2 if last else 1)
    errors: list[str] = []
    for attempt in range(attempts):
        must_fit = last and want is not None and attempt < attempts - 1
        args = (family, seed, index, attempt, want, must_fit, out, stem)
        status, info = worker.run(*args) if worker is not None else attempt_part(*args)
        if status != "ok":
            _drop_temporaries(out, stem)
        if status == "ok":
            info["attempt"] = attempt
            return info
        if status == "output-error":
            raise OutputError(str(info.get("error")))
        if status == "failed":
            errors.append(str(info.get("error")))
    raise RuntimeError(f"part {index + 1} ({family.value}) failed {attempts} times: {'; '.join(errors[-3:])}")


def generate_dataset(out_dir: str | os.PathLike[str], count: int | None, seed: int = 0,
                     families: Iterable[str | Family] | None = None, preset: str | Preset | None = None,
                     gallery: bool = False, isolate: bool = True, overwrite: bool = False) -> DatasetSummary:
    """Write ``count`` labelled parts ``part_0001.step`` + ``part_0001.features.json``, ... into ``out_dir``.

    Args:
        out_dir: output folder (created when missing).
        count: number of PARTS (with a preset: the parts its features are spread over; None = preset default).
        seed: everything follows from it: the same seed gives the same files.
        families: base families to draw from (names or :class:`Family`); None = all.
        preset: ``"paper-like"`` (75 boss / 87 rib / 23 other) or ``"large"`` (240 / 240 / 240).
        gallery: also write ``gallery.png`` (parts of every family, faces coloured by label).
        isolate: build parts in a helper process (a kernel crash then costs one retry, not the run).
        overwrite: replace an earlier ``ffc synth`` output in ``out_dir`` (otherwise it must be empty or new).

    Returns:
        A :class:`DatasetSummary` (parts, features per label, seconds per part and per feature).

    Raises:
        InputError: bad count, seed, family or preset (the message lists the known names).
        OutputError: the folder cannot be created or written, or is not empty (see :mod:`ffc_cad.synth.outdir`).
    """
    n, fams, pre = _check_args(count, seed, families, preset)
    out = prepare_output_dir(out_dir, overwrite)
    plan = plan_parts(n, seed, fams, pre)
    t_all = time.perf_counter()
    totals: Counter[str] = Counter()
    records: list[PartRecord] = []
    gallery_parts: dict[Family, list[tuple[Path, Path, str]]] = {}
    width = max(4, len(str(n)))
    worker = Worker() if isolate else None
    try:
        _generate_parts(plan, worker, seed, n, width, out, totals, records, gallery_parts)
    finally:
        if worker is not None:
            worker.close()
    elapsed = time.perf_counter() - t_all
    nfeat = sum(totals.values())
    summary = DatasetSummary(str(out), n, {lab.value: totals.get(lab.value, 0) for lab in Label}, elapsed,
                             elapsed / n, elapsed / max(nfeat, 1), records)
    return _finish(summary, out, seed, fams, pre, gallery, gallery_parts)


def _generate_parts(plan: list[tuple[Family, list[Label] | None]], worker: "Worker | None", seed: int, n: int,
                    width: int, out: Path, totals: Counter[str], records: list[PartRecord],
                    gallery_parts: dict[Family, list[tuple[Path, Path, str]]]) -> None:
    carry: list[Label] = []
    for i, (fam, labels) in enumerate(plan):
        t0 = time.perf_counter()
        want = None if labels is None else labels + carry
        stem = f"part_{i + 1:0{width}d}"
        info = _build_and_write(worker, fam, seed, i, want, last=(i == n - 1), out=out, stem=stem)
        carry = [Label(m) for m in info["missing"]] if want is not None else []  # type: ignore[union-attr]
        got: dict[str, int] = info["labels"]  # type: ignore[assignment]
        totals.update(got)
        records.append(PartRecord(f"{stem}.step", f"{stem}.features.json", fam.value, got, time.perf_counter() - t0,
                                  int(info["attempt"]), None if want is None else [w.value for w in want],
                                  dict(info["kinds"]), dict(info.get("params", {}))))  # type: ignore[arg-type]
        shown = gallery_parts.setdefault(fam, [])
        if len(shown) < 2:
            shown.append((out / f"{stem}.step", out / f"{stem}.features.json", f"{stem} ({fam.value})"))


def _finish(summary: DatasetSummary, out: Path, seed: int, fams: list[Family], pre: Preset | None, gallery: bool,
            gallery_parts: dict[Family, list[tuple[Path, Path, str]]]) -> DatasetSummary:
    """Write ``manifest.json`` (and the gallery) and return the summary."""
    manifest = dict(summary.to_dict(), format="ffc-synth-manifest/1", seed=int(seed),
                    families=[f.value for f in fams], preset=None if pre is None else pre.value)
    for key in ("out_dir", "seconds_total", "seconds_per_part", "seconds_per_feature", "gallery"):
        manifest.pop(key)
    for r in manifest["records"]:  # type: ignore[union-attr]
        r.pop("seconds")
    atomic_write_text(out / "manifest.json", json.dumps(manifest, indent=2) + "\n")
    if gallery:
        from ffc_cad.synth.gallery import write_gallery

        panels = [p for fam in fams for p in gallery_parts.get(fam, [])]
        summary.gallery = str(write_gallery(panels, out / "gallery.png", columns=4))
    return summary


def generator_fingerprint() -> str:
    """SHA-256 of the generator's sources (``ffc_cad/synth/*.py``, in name order): what a set drawn by
    :func:`generate_dataset` depends on besides its seed and preset."""
    h = hashlib.sha256()
    for path in sorted(Path(__file__).resolve().parent.glob("*.py")):
        h.update(path.name.encode() + b"\0" + path.read_bytes())
    return h.hexdigest()


def cached_dataset(folder: str | os.PathLike[str], seed: int, preset: str) -> Path:
    """``folder`` holding the ``preset`` set of ``seed``, drawn once and reused (benchmarks' build folders).

    It is drawn again unless its manifest names the same seed and preset and its ``generator.sha256``
    stamp is today's :func:`generator_fingerprint` (a set drawn by an older generator is not today's).

    Returns:
        The folder.
    """
    out = Path(folder)
    manifest, stamp = out / "manifest.json", out / "generator.sha256"
    fingerprint = generator_fingerprint()
    if manifest.is_file() and stamp.is_file():
        m = json.loads(manifest.read_text())
        if m.get("preset") == preset and m.get("seed") == seed and stamp.read_text() == fingerprint:
            return out
    out.parent.mkdir(parents=True, exist_ok=True)
    # the stamp is this function's own file, not ffc synth's: left in place, the overwrite refuses the folder
    stamp.unlink(missing_ok=True)
    t0 = time.perf_counter()
    generate_dataset(out, None, seed, preset=preset, overwrite=True)
    stamp.write_text(fingerprint)
    print(f"generated {out} in {time.perf_counter() - t0:.0f} s", flush=True)
    return out
