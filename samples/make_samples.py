"""Build the bundled sample parts with build123d and write their feature maps.

Each sample is a cast-like part with a few features placed by hand; a feature's faces are found by a
region rule (all faces of the result that lie inside the feature's own box, above the base surface),
so the labels come from construction. Run from the repo root: ``make samples``.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

from ffc_cad.extras import Extra, MissingExtra, require

try:
    require("build123d", Extra.SYNTH, "samples/make_samples.py")
except MissingExtra as exc:
    print(f"error: {exc}", file=sys.stderr)
    sys.exit(2)

from build123d import (  # noqa: E402
    Align,
    Axis,
    Box,
    BuildPart,
    BuildSketch,
    Cylinder,
    Locations,
    Mode,
    Plane,
    Pos,
    Rot,
    Sphere,
    SlotCenterToCenter,
    export_step,
    extrude,
    fillet,
)

from ffc_cad.cad.reader import load_part
from ffc_cad.featuremap import make_feature_map, save_feature_map

HERE = Path(__file__).resolve().parent
CA = (Align.CENTER, Align.CENTER, Align.MIN)


@dataclass
class Region:
    """A feature's box: faces wholly inside it and not below ``z_min`` belong to the feature."""

    id: str
    label: str
    lo: tuple[float, float, float]
    hi: tuple[float, float, float]


def label_faces(step: Path, regions: list[Region], tol: float = 1e-3) -> list[tuple[str, list[int], str]]:
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib

    part = load_part(step)
    out = []
    for r in regions:
        faces = []
        for i, f in enumerate(part.faces, start=1):
            box = Bnd_Box()
            BRepBndLib.AddOptimal_s(f, box, False, False)
            lo, hi = box.CornerMin(), box.CornerMax()
            inside = all(
                a >= b - tol and c <= d + tol
                for a, b, c, d in zip((lo.X(), lo.Y(), lo.Z()), r.lo, (hi.X(), hi.Y(), hi.Z()), r.hi)
            )
            if inside:
                faces.append(i)
        if not faces:
            raise SystemExit(f"{step.name}: region {r.id} holds no face")
        out.append((r.id, faces, r.label))
    return out


def bracket() -> tuple[object, list[Region]]:
    """Plate with a through-hole boss, a straight rib and a dome (other)."""
    with BuildPart() as p:
        Box(140, 90, 10, align=(Align.CENTER, Align.CENTER, Align.MAX))
        with Locations((-40, 10, 0)):
            Cylinder(11, 22, align=CA)
        with Locations((20, -20, 0)):
            Box(70, 5, 16, align=CA)
        with Locations((40, 25, -8)):
            Sphere(18)
        base_top = p.edges().filter_by_position(Axis.Z, -0.01, 0.01)
        fillet(base_top.filter_by(lambda e: e.length < 200), 2.0)
        with Locations((-40, 10, 22)):
            Cylinder(5.5, 40, align=(Align.CENTER, Align.CENTER, Align.MAX), mode=Mode.SUBTRACT)
    regions = [
        Region("boss-1", "boss", (-54, -4, -10.01), (-26, 24, 23)),  # its hole runs through the plate
        Region("rib-1", "rib", (-18, -25.5, -0.01), (58, -14.5, 17)),
        Region("dome-1", "other", (18, 3, -0.01), (62, 47, 12)),
    ]
    return p.part, regions


def lever() -> tuple[object, list[Region]]:
    """An arm with a boss at each end (one with a blind hole, one solid) and a rib along it."""
    with BuildPart() as p:
        with BuildSketch():
            SlotCenterToCenter(110, 40)
        extrude(amount=-12)
        with Locations((-55, 0, 0)):
            Cylinder(13, 18, align=CA)
        with Locations((55, 0, 0)):
            Cylinder(9, 10, align=CA)
        with Locations((0, 0, 0)):
            Box(60, 4, 9, align=CA)
        top = p.edges().filter_by_position(Axis.Z, -0.01, 0.01)
        fillet(top.filter_by(lambda e: e.length < 100), 1.5)
        with Locations((-55, 0, 18)):
            Cylinder(6, 12, align=(Align.CENTER, Align.CENTER, Align.MAX), mode=Mode.SUBTRACT)
    regions = [
        Region("boss-a", "boss", (-70, -15, -0.01), (-40, 15, 19)),
        Region("boss-b", "boss", (44, -11, -0.01), (66, 11, 11)),
        Region("rib-1", "rib", (-32, -4, -0.01), (32, 4, 10)),
    ]
    return p.part, regions


def housing() -> tuple[object, list[Region]]:
    """A block with a wall, a gusset rib against it, a rectangular pad and a tapered boss."""
    with BuildPart() as p:
        Box(120, 100, 14, align=(Align.CENTER, Align.CENTER, Align.MAX))
        with Locations((0, 40, 0)):
            Box(120, 8, 40, align=CA)
        with BuildSketch(Plane.YZ.offset(-30)) as s:
            from build123d import Polygon

            Polygon((36, 0), (36, 30), (6, 0), align=None)
        extrude(amount=2, both=True)
        with Locations((25, -15, 0)):
            Box(40, 26, 5, align=CA)
        with Locations((-35, -25, 0)):
            Cylinder(10, 16, align=CA)
        # the pad and the boss blend into the block; the wall and gusset keep sharp edges
        edges = p.edges().filter_by_position(Axis.Z, -0.01, 0.01).filter_by_position(Axis.Y, -40, 0)
        fillet(edges, 1.0)
    regions = [
        Region("gusset-1", "rib", (-33, 5, -0.01), (-27, 36.01, 31)),
        Region("pad-1", "other", (3, -30, -0.01), (47, 0, 6)),
        Region("boss-1", "boss", (-47, -37, -0.01), (-23, -13, 17)),
    ]
    return p.part, regions


SAMPLES = {"bracket": bracket, "lever": lever, "housing": housing}


def main() -> int:
    for name, build in SAMPLES.items():
        solid, regions = build()
        step = HERE / f"{name}.step"
        export_step(solid, str(step))
        feats = label_faces(step, regions)
        save_feature_map(make_feature_map(step.name, feats), HERE / f"{name}.features.json")
        print(name, {fid: (lab, len(fs)) for fid, fs, lab in feats})
    return 0


if __name__ == "__main__":
    sys.exit(main())
