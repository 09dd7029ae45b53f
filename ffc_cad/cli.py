"""The ``ffc`` command line: STEP in, labels out.

Exit codes (see :class:`ffc_cad.errors.ExitCode`): 0 success, 2 bad input (one line ``error: ...`` on
stderr, no traceback, no output file left), 3 some features could not be classified (report and STEP
written, those features with ``"label": null`` and an ``"error"``), 1 an internal error (a bug; ``FFC_DEBUG=1`` shows the
traceback), 130 interrupted. Results go to stdout, messages to stderr, so ``ffc classify ... --report -``
can feed a pipe.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import traceback
from pathlib import Path
from typing import Callable, Sequence

from ffc_cad import __version__
from ffc_cad.errors import ExitCode, FFCError, InputError
from ffc_cad.fileio import check_writable
from ffc_cad.params import LEARNERS, Params, ParamsError, ThicknessSign

__all__ = ["main", "build_parser"]


def _progress_printer(label: str) -> Callable[[int, int, str], None] | None:
    """A one-line progress display on stderr, only when stderr is a terminal."""
    if not sys.stderr.isatty():
        return None

    def show(done: int, total: int, name: str) -> None:
        width = 30
        filled = int(width * done / max(total, 1))
        sys.stderr.write(f"\r{label} [{'#' * filled}{'.' * (width - filled)}] {done}/{total} {name[:30]:<30}")
        if done >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return show


def _out_path(value: str | None) -> Path | None:
    """An output that may go to stdout: None for ``-`` (or not given), else a checked path."""
    if value is None or value == "-":
        return None
    p = Path(value)
    check_writable(p)
    return p


def _file_path(value: str | None, option: str) -> Path | None:
    """An output that must be a file (a STEP, a model): ``-`` is refused before any work."""
    if value == "-":
        raise InputError(f"{option} -: this output cannot go to stdout; give a file name")
    return _out_path(value)


#: ``ffc train`` / ``ffc evaluate`` options -> Params fields
_PARAM_OPTIONS = {"seed": "seed", "n_words": "n_words", "k": "k_neighbors", "th_sign": "th_sign",
                  "th_max_mm": "th_max_mm", "th_weight": "th_weight", "shape_weight": "shape_weight",
                  "edge_mm": "target_edge_mm", "casting_weight": "casting_weight", "classifier": "classifier"}


def _params_from_args(base: Params, args: argparse.Namespace) -> Params:
    """``base`` with the options that were given; a bad value raises ParamsError before any work."""
    given = {field: getattr(args, opt) for opt, field in _PARAM_OPTIONS.items() if getattr(args, opt, None) is not None}
    return Params.from_dict({**base.to_dict(), **given})


def _workers(args: argparse.Namespace) -> int | None:
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be at least 1, got {args.workers}")
    return args.workers


def cmd_classify(args: argparse.Namespace) -> int:
    from ffc_cad import api
    from ffc_cad.pipeline import MESH_SUFFIXES

    part = Path(args.part)
    report_path = _out_path(args.report)
    step_path = _file_path(args.out, "--out")
    for p in (report_path, step_path):
        if p is not None and p.resolve() == part.resolve():
            raise InputError("an output path is the input file (the input is never overwritten)", p)
    is_mesh = part.suffix.lower() in MESH_SUFFIXES
    if not is_mesh and args.features is None:
        raise InputError("--features MAP.json is required for STEP/BREP input", part)
    if not part.is_file():
        raise InputError("file not found", part)
    if is_mesh:
        features = None
    elif args.features == "auto":
        features = "auto"
    else:
        features = Path(args.features)
    mesh_path = _out_path(args.mesh)
    report = api.classify(part, features, model=args.model, out_step=step_path)
    if report.surface_model and not args.quiet:
        print(f"note: {part}: a surface model (faces, no solid): sewn, normals follow the faces", file=sys.stderr)
    if features == "auto" and not report.features:
        print(f"{part}: no protruding features found; nothing to classify", file=sys.stderr)
    if args.report == "-":
        sys.stdout.write(report.to_json())
        if not args.quiet:
            print(report.table(), file=sys.stderr)
    else:
        if report_path is not None:
            report.write(report_path)
        if not args.quiet:
            print(report.table())
            for p, what in ((report_path, "report"), (step_path, "labeled STEP")):
                if p is not None:
                    print(f"{what}: {p}")
    for f in report.failed():
        print(f"warning: feature {f.id!r} not classified: {f.error}", file=sys.stderr)
    status = ExitCode.SOME_FEATURES_FAILED if report.failed() else ExitCode.OK
    if mesh_path is not None:
        from ffc_cad.mesh_command import print_mesh_result

        result = api.mesh_part(part, report, out=mesh_path)
        return max(status, print_mesh_result(result, None, quiet=args.quiet or args.report == "-"))
    return status


def cmd_train(args: argparse.Namespace) -> int:
    from ffc_cad import api

    params = _params_from_args(Params(), args)
    workers = _workers(args)
    out = _file_path(args.out, "--out")
    clf = api.train(args.dataset, params=params, out=out, progress=_progress_printer("describing"), workers=workers,
                    scheduler=args.scheduler)
    for fid, reason in clf.metadata_.get("skipped", []):
        print(f"warning: left out {fid}: {reason}", file=sys.stderr)
    counts = {str(c): int((clf.labels_ == i).sum()) for i, c in enumerate(clf.classes_)}
    summary = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
    print(f"trained on {sum(counts.values())} features ({summary}); model: {out}")
    return ExitCode.OK


def cmd_synth(args: argparse.Namespace) -> int:
    from ffc_cad.synth import generate_dataset

    out_dir = Path(args.out_dir)
    summary = generate_dataset(
        out_dir,
        count=args.count if args.count is not None or args.preset else 10,
        seed=args.seed,
        families=args.families,
        preset=args.preset,
        gallery=args.gallery,
        overwrite=args.overwrite,
    )
    feats = ", ".join(f"{k} {v}" for k, v in sorted(summary.features.items()))
    print(
        f"wrote {summary.parts} parts ({feats}) to {summary.out_dir} in {summary.seconds_total:.1f} s "
        f"({summary.seconds_per_part:.2f} s per part, {summary.seconds_per_feature:.2f} s per feature)"
    )
    if summary.gallery:
        print(f"gallery: {summary.gallery}")
    return ExitCode.OK


def cmd_evaluate(args: argparse.Namespace) -> int:
    from ffc_cad import api
    from ffc_cad.evaluation import run_evaluation
    from ffc_cad.evaluation.recipes import evaluation_params

    report_dir = Path(args.report_dir)
    if report_dir.exists() and not report_dir.is_dir():
        raise InputError("--report-dir is not a folder", report_dir)
    model = api.load_model(args.model or None)  # the held-out model, or the shipped recipe to cross-validate
    overrides = {field: getattr(args, opt) for opt, field in _PARAM_OPTIONS.items() if getattr(args, opt) is not None}
    params = evaluation_params(model.params_, overrides, paper=args.paper)
    workers = _workers(args)
    if args.model is not None:
        return _evaluate_model(model, params, args, report_dir, workers)
    result = run_evaluation(
        Path(args.dataset),
        folds=args.folds,
        seed=args.fold_seed,
        report_dir=report_dir,
        sweep=args.sweep,
        params=params,
        progress=sys.stderr.isatty(),
    )
    summary = result.get("summary") if isinstance(result, dict) else None
    if summary:
        print(summary if isinstance(summary, str) else json.dumps(summary, indent=2))
    print(f"report: {report_dir / 'report.md'}")
    return ExitCode.OK


def _evaluate_model(model, params: Params, args: argparse.Namespace, report_dir: Path, workers: int | None) -> int:
    from ffc_cad.evaluation.holdout import score_model
    from ffc_cad.learning.recipe import with_recipe

    try:
        clf = with_recipe(model, params)
    except ValueError as exc:
        raise InputError(str(exc), args.model or None) from None
    name = args.model or "bundled"
    rep = score_model(clf, Path(args.dataset), model_name=name, report_dir=report_dir, workers=workers,
                      progress=_progress_printer("describing"))
    rec = ", ".join(f"{c} {v:.3f}" for c, v in rep["recall"].items() if v is not None)
    print(f"{rep['n_features']} features, {name} model ({rep['config']['vector']}, {rep['config'].get('learner', 'knn')}, "
          f"K_N {rep['config']['k_neighbors']}): "
          f"accuracy {rep['accuracy']:.3f} (recall {rec})")
    print(f"report: {report_dir / 'holdout.md'}")
    return ExitCode.OK


def cmd_extract(args: argparse.Namespace) -> int:
    from ffc_cad.cad.extract import extract_features
    from ffc_cad.cad.reader import load_part
    from ffc_cad.featuremap import FeatureMap, save_feature_map

    part_path = Path(args.part)
    out = _out_path(args.out)
    feats = extract_features(load_part(part_path))
    if not feats:  # a valid answer, not an error: the map is written empty
        print(f"{part_path}: no protruding features found; the feature map is empty", file=sys.stderr)
    rel = os.path.relpath(part_path.resolve(), (out or Path.cwd()).resolve().parent) if out else str(part_path)
    fmap = FeatureMap(part=rel, features=feats)
    if out is None:
        sys.stdout.write(json.dumps(fmap.to_dict(), indent=2) + "\n")
    else:
        save_feature_map(fmap, out)
        print(f"{len(feats)} features -> {out}")
    return ExitCode.OK


def cmd_label(args: argparse.Namespace) -> int:
    from ffc_cad.cad.labels import write_labeled_step
    from ffc_cad.cad.reader import load_part
    from ffc_cad.classes import colour_for, face_name_for
    from ffc_cad.featuremap import load_feature_map

    part_path = Path(args.part)
    out = _file_path(args.out, "--out")
    if out is not None and part_path.exists() and out.resolve() == part_path.resolve():
        raise InputError("the output path is the input file (the input is never overwritten)", out)
    fmap = load_feature_map(args.features)
    unlabelled = [f.id for f in fmap.features if f.label is None]
    if unlabelled:
        raise InputError(f"feature {unlabelled[0]!r} has no label", args.features)
    part = load_part(part_path)
    fmap.validate_faces(part.n_faces)
    faces = {n: (face_name_for(f.label, f.id), colour_for(f.label)) for f in fmap.features for n in f.faces}
    write_labeled_step(part, faces, out)  # type: ignore[arg-type]
    print(f"{len(fmap.features)} features, {len(faces)} faces labeled -> {out}")
    return ExitCode.OK


def cmd_faces(args: argparse.Namespace) -> int:
    from ffc_cad.cad.reader import face_table, load_part

    table = face_table(load_part(args.part))
    if args.json:
        sys.stdout.write(json.dumps(table, indent=1) + "\n")
    else:
        for row in table:
            c = row["centre_mm"]
            print(
                f"{row['name']:<8} {row['surface']:<10} {row['area_mm2']:>12.3f} mm2  "
                f"centre ({c[0]:.3f}, {c[1]:.3f}, {c[2]:.3f})"
            )
    return ExitCode.OK


def cmd_batch(args: argparse.Namespace) -> int:
    from ffc_cad.batch import PartStatus, run_batch

    res = run_batch(args.input, args.out_dir, features=args.features or "map-or-auto", model=args.model,
                    mesh=args.mesh, workers=args.workers, scheduler=args.scheduler,
                    timeout=args.timeout or None, progress=not args.quiet)
    for row in res.rows:
        if row.status is PartStatus.FAILED:
            print(f"error: {row.error}", file=sys.stderr)
    print(f"{len(res.rows)} parts: {res.count(PartStatus.OK)} classified ({res.n_features} features), "
          f"{res.count(PartStatus.SKIPPED)} already done, {res.failed} failed, in {res.seconds:.1f} s "
          f"({res.backend}); summary: {res.summary_jsonl}")
    return ExitCode.SOME_FEATURES_FAILED if res.failed else ExitCode.OK


def cmd_model(args: argparse.Namespace) -> int:
    from ffc_cad import api

    clf = api.load_model(args.model)
    info = api.model_summary(clf, args.model)
    info["file"] = str(args.model or api.default_model_path())
    sys.stdout.write(json.dumps(info, indent=2) + "\n")
    return ExitCode.OK


def _add_param_options(p: argparse.ArgumentParser, base: str) -> None:
    """The method options of ``ffc train`` and ``ffc evaluate``; unset ones keep ``base``'s values."""
    d = Params()
    p.add_argument("--seed", type=int, help=f"seed of key points and codebook ({base}: {d.seed})")
    p.add_argument("--n-words", type=int, help=f"visual words N_w ({base}: {d.n_words})")
    p.add_argument("-k", type=int, help=f"neighbours K_N ({base}: {d.k_neighbors})")
    p.add_argument("--th-sign", choices=[s.value for s in ThicknessSign],
                   help=f"thickness histogram pairs ({base}: {d.th_sign.value})")
    p.add_argument("--th-max-mm", type=float, help=f"thickness range in mm ({base}: {d.th_max_mm:g})")
    p.add_argument("--th-weight", type=float, help=f"weight of the TH block ({base}: {d.th_weight:g})")
    p.add_argument("--shape-weight", type=float,
                   help=f"weight of the orientation-and-proportion block; 0 = the paper's vector ({base}: {d.shape_weight:g})")
    p.add_argument("--edge-mm", type=float, help=f"mesh edge length in mm ({base}: {d.target_edge_mm:g})")
    p.add_argument("--casting-weight", type=float,
                   help=f"weight of the casting-engineer block; 0 = left out ({base}: {d.casting_weight:g})")
    p.add_argument("--classifier", choices=LEARNERS, help=f"the learner ({base}: {d.classifier})")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ffc",
        description="Free-form feature classification (boss / rib / other) on CAD models for FE meshing.",
        epilog="Exit codes: 0 ok, 2 bad input (one-line error on stderr), 3 some features not classified "
               "or, for batch, some parts failed (outputs written), 4 a meshing rule not met (ffc mesh --check), "
               "1 internal error, 130 interrupted.",
    )
    parser.add_argument("--version", action="version", version=f"ffc {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser("classify", help="classify the features of a part", description=(
        "Classify each feature (a group of faces) of a STEP/BREP part, or a whole STL/OBJ/PLY mesh as one "
        "feature. Prints a table; writes a JSON report and, with --out, a STEP whose classified faces carry "
        "names ffc:<label>:<id> and class colours. The input file is never modified."))
    p.add_argument("part", help="the part: .step/.stp/.brep, or a mesh .stl/.obj/.ply (one feature)")
    p.add_argument("--features", metavar="MAP.json",
                   help="feature map (ffc-features/1), or 'auto' to extract the features; required for STEP/BREP")
    p.add_argument("--report", metavar="OUT.json", help="write the JSON report here ('-' for stdout)")
    p.add_argument("--out", metavar="LABELED.step", help="write the labeled STEP here")
    p.add_argument("--model", metavar="MODEL", help="model file (default: the bundled model)")
    p.add_argument("--mesh", metavar="MESH.inp", help="also write the FE mesh with the default rules (see 'ffc mesh')")
    p.add_argument("-q", "--quiet", action="store_true", help="print no table")
    p.set_defaults(func=cmd_classify)

    p = sub.add_parser("train", help="train a model on labelled dataset folders", description=(
        "Train a classifier on DATASET_DIR, which holds PART.step + PART.features.json pairs with labels; "
        "several folders are pooled into one training set (e.g. generated parts and labelled real parts). "
        "Any lower-case labels are classes: new classes need only labelled samples."))
    p.add_argument("dataset", metavar="DATASET_DIR", nargs="+")
    p.add_argument("--out", metavar="MODEL", required=True, help="model file to write (.npz)")
    _add_param_options(p, "the defaults of ffc_cad.params.Params")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: CPU count)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="describe on a Dask cluster (default: $FFC_DASK_SCHEDULER)")
    p.set_defaults(func=cmd_train)

    p = sub.add_parser("synth", help="generate labelled synthetic parts with build123d", description=(
        "Write PART.step + PART.features.json pairs of generated parts carrying bosses, ribs and other features."))
    p.add_argument("out_dir", metavar="OUT_DIR")
    p.add_argument("--count", type=int, default=None,
                   help="number of parts (default 10; with --preset: the preset's own)")
    p.add_argument("--seed", type=int, default=0, help="seed (default %(default)s)")
    p.add_argument("--families", nargs="+", metavar="FAMILY", help="restrict to these feature families")
    p.add_argument("--preset", choices=["paper-like", "large"], help="a benchmark dataset: paper-like = 75 boss / 87 rib / 23 other, large = 240 each")
    p.add_argument("--gallery", action="store_true", help="also write gallery.png")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an earlier ffc synth output in OUT_DIR (otherwise OUT_DIR must be new or empty)")
    p.set_defaults(func=cmd_synth)

    p = sub.add_parser("evaluate", help="cross-validate on a labelled dataset (the paper's Tables 2-3, Fig. 10), "
                       "or score a model on one", description=(
        "Without --model: stratified k-fold cross-validation of the shipped recipe (the bundled model's "
        "parameters, changed by the options below) and of the paper's vectors and other classifiers on the "
        "same folds. With --model: score that model (or, with --model alone, the bundled one) on DATASET_DIR, "
        "no cross-validation: the held-out figure."))
    p.add_argument("dataset", metavar="DATASET_DIR")
    p.add_argument("--model", nargs="?", const="", default=None, metavar="MODEL",
                   help="score this model file on DATASET_DIR (no value: the bundled model)")
    p.add_argument("--paper", action="store_true",
                   help="the paper's exact method: [BoF | TH], K_N 3, no shape block")
    p.add_argument("--folds", type=int, default=10, help="folds (default %(default)s)")
    p.add_argument("--fold-seed", type=int, default=0, help="fold shuffling seed (default %(default)s)")
    p.add_argument("--report-dir", default="evaluation-report", help="output folder (default %(default)s)")
    p.add_argument("--sweep", action="store_true", help="add the N_w x key point density sweep")
    _add_param_options(p, "the bundled model's")
    p.add_argument("--workers", type=int, default=None, help="worker processes (--model; default: CPU count)")
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser("extract", help="propose the features (face groups) of a part as a feature map",
                       description="Find protrusions (bosses, ribs, pads, ...) automatically and write them as a "
                       "feature map without labels, to review or to pass to 'ffc classify --features'.")
    p.add_argument("part")
    p.add_argument("--out", metavar="MAP.json", help="write the map here (default: stdout)")
    p.set_defaults(func=cmd_extract)

    p = sub.add_parser("label", help="write a feature map's own labels onto the faces of a STEP",
                       description="Write PART as STEP with each face of every labelled feature of MAP named "
                       "ffc:<label>:<id> and coloured by class (ground truth, or labels edited by hand).")
    p.add_argument("part")
    p.add_argument("--features", metavar="MAP.json", required=True)
    p.add_argument("--out", metavar="LABELED.step", required=True)
    p.set_defaults(func=cmd_label)

    p = sub.add_parser("faces", help="list a part's faces (FaceN, surface type, area, centre)")
    p.add_argument("part")
    p.add_argument("--json", action="store_true", help="JSON output")
    p.set_defaults(func=cmd_faces)

    from ffc_cad.mesh_command import add_mesh_parser

    add_mesh_parser(sub)

    p = sub.add_parser("batch", help="classify a folder or list of parts, resumably, on local processes or Dask",
                       description="Classify every part of INPUT_DIR (or listed in LIST.txt, one path a line) as "
                       "'ffc classify' would, writing NAME.report.json and NAME.labeled.step to --out-dir, plus "
                       "summary.jsonl and summary.csv. Re-running skips parts done with the same input, model "
                       "and settings. A failing part never stops the batch. Exit code 3: some parts failed.")
    p.add_argument("input", metavar="INPUT_DIR|LIST.txt")
    p.add_argument("--out-dir", required=True, metavar="DIR")
    p.add_argument("--features", choices=["auto", "maps"], default=None,
                   help="auto: always extract; maps: always PART.features.json (default: the map when present, "
                   "else auto)")
    p.add_argument("--model", metavar="MODEL", help="model file (default: the bundled model)")
    p.add_argument("--mesh", action="store_true", help="also write NAME.msh with the feature meshing rules")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: FFC_WORKERS or CPUs)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="Dask scheduler, e.g. tcp://host:8786 (default: $FFC_DASK_SCHEDULER; none = local)")
    p.add_argument("--timeout", type=float, default=600.0,
                   help="seconds per part before it is stopped and reported (default %(default)s; 0 = none)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_batch)

    p = sub.add_parser("model", help="show what a model file holds (default: the bundled model)")
    p.add_argument("model", nargs="?", default=None)
    p.set_defaults(func=cmd_model)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except (FFCError, ParamsError) as exc:  # ParamsError: a bad option value, found before any work
        print(f"error: {exc}", file=sys.stderr)
        return int(getattr(exc, "exit_code", ExitCode.BAD_INPUT))
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return int(ExitCode.INTERRUPTED)
    except Exception as exc:  # noqa: BLE001 - the last line of defence: one line, not a traceback
        if os.environ.get("FFC_DEBUG"):
            traceback.print_exc()
        msg = " ".join(str(exc).split()) or exc.__class__.__name__
        print(f"error: internal error ({exc.__class__.__name__}): {msg}", file=sys.stderr)
        return int(ExitCode.INTERNAL)


if __name__ == "__main__":
    sys.exit(main())
