"""Boss builders: round, tapered, elliptical, obround, stubby and lug bosses, with or without holes (blind
holes are sometimes hexagonal or square sockets)."""

from __future__ import annotations

import math

import build123d as bd
import numpy as np

from ffc_cad.synth.shapes import (SiteInfo, chamfer_top, draft_ok, feature_size, hole_tool, kernel_safe, prism, socket_sides,
                                  top_edges, try_fillet)
from ffc_cad.synth.types import FeatureKind, FeatureSpec

__all__ = ["build_boss", "BOSS_KINDS"]

BOSS_KINDS = (FeatureKind.BOSS_ROUND, FeatureKind.BOSS_ELLIPTIC, FeatureKind.BOSS_OBROUND,
              FeatureKind.BOSS_STUBBY, FeatureKind.BOSS_LUG)


def _section(kind: FeatureKind, a: float, b: float) -> bd.Sketch:
    if kind is FeatureKind.BOSS_ELLIPTIC or (kind is FeatureKind.BOSS_STUBBY and b < a):
        return bd.Sketch() + bd.Ellipse(a, b)
    if kind is FeatureKind.BOSS_OBROUND:
        return bd.Sketch() + bd.SlotOverall(2 * a, 2 * b)
    return bd.Sketch() + bd.Circle(a)


@kernel_safe
def build_boss(kind: FeatureKind, rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    """Build a random boss of ``kind`` that fits ``site``.

    Args:
        kind: one of :data:`BOSS_KINDS`.
        rng: random generator.
        site: free space, burial depth and hole permissions at the site.

    Returns:
        The feature, or None when the site is too small.
    """
    space = site.space
    if space < 4.0:
        return None
    bf = 0.0 if rng.random() < 0.3 else float(rng.uniform(0.5, 5.0))
    a = feature_size(rng, 2.5, min(32.0, space - 0.5))  # foot half-size (major)
    bf = min(bf, max(0.0, space - a - 0.5), 0.3 * a)
    if kind is FeatureKind.BOSS_LUG:
        bf = 0.0  # a blend running out at the wall edge crashes OCCT's fillet
    if kind in (FeatureKind.BOSS_ROUND, FeatureKind.BOSS_LUG) or (
        kind is FeatureKind.BOSS_STUBBY and rng.random() < 0.7
    ):
        b = a
    else:
        b = a * float(rng.uniform(0.4, 0.85))
    d2 = 2 * b
    if kind is FeatureKind.BOSS_STUBBY:
        h = max(2.0, d2 * float(rng.uniform(0.12, 0.5)))
    elif kind is FeatureKind.BOSS_LUG:
        h = max(3.0, d2 * float(rng.uniform(0.3, 1.4)))
    else:
        h = float(np.clip(d2 * rng.uniform(0.4, 2.3), 3.0, 80.0))
    draft = 0.0 if rng.random() < 0.35 else float(rng.uniform(0.5, 5.0))
    draft = draft_ok(2 * b, h, draft, 1.2 * b)
    grow = site.embed * math.tan(math.radians(draft))
    embed = site.embed
    solid = prism(_section(kind, a + grow, b + grow), -embed, h + embed, draft)
    b_top = b - h * math.tan(math.radians(draft))
    # holes
    hole = "none"
    if kind is not FeatureKind.BOSS_STUBBY:
        hole = str(rng.choice(["none", "blind", "through"], p=[0.3, 0.35, 0.35]))
        if hole == "through" and not site.through_ok:
            hole = "blind"
    rh = b_top * float(rng.uniform(0.3, 0.65)) if hole != "none" else 0.0
    sides = socket_sides(rng, 0.25) if hole == "blind" else 0
    reach = rh / math.cos(math.pi / sides) if sides else rh  # a socket's corners reach further than its flats
    if hole != "none" and (b_top - reach < 1.2 or rh < 1.0):
        hole, rh, sides, reach = "none", 0.0, 0, 0.0
    wall = b_top - reach if hole != "none" else b_top
    # top edge: fillet or chamfer
    top = str(rng.choice(["none", "fillet", "chamfer"], p=[0.3, 0.45, 0.25]))
    size = min(3.0, 0.3 * h, 0.45 * wall) * float(rng.uniform(0.3, 1.0))
    used = 0.0
    if top != "none" and size >= 0.3:
        edges = top_edges(solid, 0.9, h - 1e-3)
        if top == "fillet":
            solid, used = try_fillet(solid, edges, size)
        else:
            solid, used = chamfer_top(solid, h, size, float(rng.uniform(30.0, 60.0)))
    through = None
    if hole == "blind":
        depth = max(2.0, h * float(rng.uniform(0.3, 0.9)))
        solid = solid - hole_tool(rh, h, depth, sides, float(rng.uniform(0, 90)))
    elif hole == "through":
        length = h + site.thickness + 6.0 + rh * rh / 40.0
        through = bd.Pos(0, 0, h + 1.0 - length) * bd.Cylinder(rh, length, align=(bd.Align.CENTER,) * 2 + (bd.Align.MIN,))
    params = {"a": a, "b": b, "height": h, "draft_deg": draft, "hole": hole, "hole_r": rh, "hole_sides": sides, "top": top,
              "top_size": used, "base_fillet": bf}
    return FeatureSpec(kind, solid, 0.0, a + grow + bf, bf, through, params)
