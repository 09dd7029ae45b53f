"""``ffc mesh``: the FE mesh that follows the feature rules (and ``ffc classify --mesh``)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ffc_cad.errors import ExitCode, InputError
from ffc_cad.fileio import check_writable

__all__ = ["add_mesh_parser", "cmd_mesh", "CHECK_FAILED", "print_mesh_result"]

CHECK_FAILED = ExitCode.RULE_NOT_MET  #: ``ffc mesh --check``: a rule is violated (the mesh is still written)


def _check_out(out: Path, value: str | None) -> Path:
    p = Path(value) if value else out.with_name(out.stem + ".check.json")
    check_writable(p)
    return p


def print_mesh_result(result, check_json: Path | None, quiet: bool = False) -> int:  # noqa: ANN001
    """Print the summary (and the check table); write the check JSON. Returns the exit code."""
    if not quiet:
        print(f"mesh: {result.out} ({result.n_nodes} nodes, {result.n_elements} elements, "
              f"groups {', '.join(result.groups)}) in {result.seconds['total']:.2f} s")
    if result.check is None:
        return ExitCode.OK
    if check_json is not None:
        result.check.write(check_json)
    if not quiet:
        print(result.check.table())
        if check_json is not None:
            print(f"check: {check_json}")
    return ExitCode.OK if result.check.passed else CHECK_FAILED


def cmd_mesh(args: argparse.Namespace) -> int:
    from ffc_cad import api

    part, out = Path(args.part), Path(args.out)
    if out.exists() and out.resolve() == part.resolve():
        raise InputError("the output path is the input file (the input is never overwritten)", out)
    check_writable(out)
    check_json = _check_out(out, args.check_json) if args.check else None
    result = api.mesh_part(part, Path(args.labels), rules=args.rules, out=out, size_mm=args.size,
                           volume=args.volume, check=args.check)
    return print_mesh_result(result, check_json)


def add_mesh_parser(sub) -> None:  # noqa: ANN001 - argparse's private subparsers action
    """Register ``ffc mesh``."""
    p = sub.add_parser("mesh", help="FE mesh of a part that follows the feature rules", description=(
        "Mesh the whole part with gmsh (surface, or tetrahedra with --volume), applying the meshing rules of "
        "each labelled feature's class (default: the paper's: 15-degree node steps on every circular edge of "
        "a boss, <= 3 mm node spacing on every convex edge of a rib). One group per feature <LABEL>_<id> "
        "and PART. --check measures every rule on the written file."),
        epilog=f"Exit codes: 0 ok, 2 bad input, {CHECK_FAILED} a rule is violated (--check; the mesh is written).")
    p.add_argument("part", help="the part (.step/.stp/.brep)")
    p.add_argument("--labels", metavar="LABELS.json", required=True,
                   help="a classification report (ffc-report/1) or a labelled feature map (ffc-features/1)")
    p.add_argument("--out", metavar="MESH", required=True, help="mesh file: .inp (CalculiX/Abaqus), .msh, .vtu")
    p.add_argument("--rules", metavar="RULES.toml", help="rules file (default: the bundled paper rules)")
    p.add_argument("--size", type=float, metavar="MM", help="global element size (default: the rules', 2 mm)")
    p.add_argument("--volume", action="store_true", help="tetrahedra (C3D4; C3D10 with element_order = 2)")
    p.add_argument("--check", action="store_true", help="measure the rules on the written mesh")
    p.add_argument("--check-json", metavar="OUT.json", help="check JSON (default: MESH stem + .check.json)")
    p.set_defaults(func=cmd_mesh)
