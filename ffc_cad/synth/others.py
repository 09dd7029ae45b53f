"""Builders of the "other" class: pads, domes, free-form B-spline bumps, wide ridges, frustums,
square, triangular and pentagonal prisms and low ring flanges."""

from __future__ import annotations

import math

import build123d as bd
import numpy as np

from ffc_cad.synth.shapes import (
    SiteInfo,
    chamfer_top,
    draft_ok,
    feature_size,
    kernel_safe,
    prism,
    top_edges,
    try_chamfer,
    try_fillet,
)
from ffc_cad.synth.types import FeatureKind, FeatureSpec

__all__ = ["build_other", "polygonal_prism", "OTHER_KINDS"]

OTHER_KINDS = (FeatureKind.OTHER_PAD, FeatureKind.OTHER_DOME, FeatureKind.OTHER_BUMP, FeatureKind.OTHER_RIDGE,
               FeatureKind.OTHER_FRUSTUM, FeatureKind.OTHER_PRISM, FeatureKind.OTHER_RING)

_UP = (bd.Align.CENTER, bd.Align.CENTER, bd.Align.MIN)


def _random_convex(rng: np.random.Generator, r: float) -> list[tuple[float, float]]:
    n = int(rng.integers(5, 9))
    angs = np.sort(rng.uniform(0, 2 * math.pi, n))
    rad = r * rng.uniform(0.75, 1.0, n)
    pts = np.c_[rad * np.cos(angs), rad * np.sin(angs)]
    # points sorted by angle make a star-shaped polygon; keep it only when it is convex
    hull = [np.array(p) for p in sorted(map(tuple, pts), key=lambda q: math.atan2(q[1], q[0]))]
    ok = True
    for i in range(len(hull)):
        a, b, c = hull[i - 1], hull[i], hull[(i + 1) % len(hull)]
        if (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) <= 0:
            ok = False
    if not ok or len(hull) < 3:
        return [(r * math.cos(a), r * math.sin(a)) for a in np.linspace(0, 2 * math.pi, 6, endpoint=False)]
    return [(float(p[0]), float(p[1])) for p in hull]


def _pad(rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    bf = 0.0 if rng.random() < 0.5 else float(rng.uniform(0.5, 3.0))
    r = feature_size(rng, 8.0, min(60.0, site.space - bf - 0.5))
    if r > site.space - bf - 0.5:
        return None
    shape = str(rng.choice(["rrect", "circle", "ellipse", "poly"]))
    if shape == "rrect":
        ang = rng.uniform(0.2, 1.2)
        w, l = 2 * r * math.sin(ang), 2 * r * math.cos(ang)
        sk = bd.Sketch() + bd.RectangleRounded(l, w, min(w, l) * float(rng.uniform(0.05, 0.45)))
    elif shape == "circle":
        sk = bd.Sketch() + bd.Circle(r)
    elif shape == "ellipse":
        sk = bd.Sketch() + bd.Ellipse(r, r * float(rng.uniform(0.35, 0.9)))
    else:
        sk = bd.Sketch() + bd.Polygon(*_random_convex(rng, r), align=None)
    h = float(np.clip(rng.uniform(1.0, 7.0), 1.0, 0.3 * r))
    draft = draft_ok(2 * r * 0.3, h, float(rng.uniform(0, 8)) if rng.random() < 0.7 else 0.0, 0.5 * r)
    grow = 0.0  # the section is sized at the buried bottom; the foot is slightly smaller
    solid = prism(sk, -site.embed, h + site.embed, draft)
    used = 0.0
    if rng.random() < 0.5:
        solid, used = try_fillet(solid, top_edges(solid, 0.9, h - 1e-3), min(0.7 * h, 3.0) * float(rng.uniform(0.3, 1)))
    return FeatureSpec(FeatureKind.OTHER_PAD, solid, 0.0, r + grow + bf, bf, None,
                       {"shape": shape, "size": r, "height": h, "draft_deg": draft, "top_fillet": used, "base_fillet": bf})


def _dome(rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    bf = 0.0 if rng.random() < 0.6 else float(rng.uniform(0.5, 3.0))
    a = feature_size(rng, 5.0, min(60.0, site.space - bf - 1.0))
    if a > site.space - bf - 1.0:
        return None
    hc = a * float(rng.uniform(0.15, 1.0))  # flat cap to hemisphere (a knob)
    rs = (a * a + hc * hc) / (2 * hc)
    sphere = bd.Pos(0, 0, hc - rs) * bd.Sphere(rs)
    clip = bd.Pos(0, 0, -site.embed) * bd.Cylinder(a + 0.6, site.embed + hc + 1.0, align=_UP)
    solid = sphere & clip
    return FeatureSpec(FeatureKind.OTHER_DOME, solid, 0.0, a + 0.6 + bf, bf, None,
                       {"radius": a, "height": hc, "sphere_r": rs, "base_fillet": bf})


def _ellipse_wire(z: float, a: float, b: float, dx: float, dy: float, rot: float) -> bd.Wire:
    face = bd.Plane.XY.offset(z) * bd.Pos(dx, dy) * bd.Rot(0, 0, rot) * bd.Ellipse(a, b)
    return face.faces()[0].outer_wire()


def _bump(rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    """A free-form bump: a B-spline skin lofted through drifting, shrinking, turning ellipses, closed by a
    small flat top or a point."""
    flare = float(rng.uniform(1.05, 1.25))
    r = feature_size(rng, 8.0, min(60.0, (site.space - 1.0) / flare))
    if r * flare + 1.0 > site.space:
        return None
    a, b = r, r * float(rng.uniform(0.45, 1.0))
    h = float(np.clip(r * rng.uniform(0.15, 0.7), 2.0, 35.0))
    levels = int(rng.integers(2, 5))
    wires = [_ellipse_wire(-site.embed, a * flare, b * flare, 0, 0, 0), _ellipse_wire(0.0, a, b, 0, 0, 0)]
    p = float(rng.uniform(1.2, 3.0))  # profile exponent: low = conical, high = plateau
    drift = rng.uniform(-0.25, 0.25, 2) * np.array([a, b])
    turn = float(rng.uniform(-40, 40))
    for i in range(1, levels + 1):
        t = i / (levels + 1)
        scale = max(0.12, (1 - t ** p)) * float(rng.uniform(0.9, 1.05))
        wires.append(_ellipse_wire(h * t, a * scale, b * scale, float(drift[0] * t), float(drift[1] * t), turn * t))
    top = "point" if rng.random() < 0.5 else "flat"
    if top == "point":
        sections: list = wires + [bd.Vertex(float(drift[0]), float(drift[1]), h)]
    else:
        s_top = float(rng.uniform(0.1, 0.3))
        sections = wires + [_ellipse_wire(h, a * s_top, b * s_top, float(drift[0]), float(drift[1]), turn)]
    solid = bd.Solid.make_loft(sections)
    if not solid.is_valid or solid.volume <= 0:
        return None
    return FeatureSpec(FeatureKind.OTHER_BUMP, solid, 0.0, a * flare + 0.5, 0.0, None,
                       {"a": a, "b": b, "height": h, "levels": levels, "top": top, "base_fillet": 0.0})


def _ridge(rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    w = float(rng.uniform(10.0, 40.0))
    bf = 0.0 if rng.random() < 0.5 else float(rng.uniform(0.5, 3.0))
    max_len = 2 * (site.space - w / 2 - bf - 0.5)
    if max_len < max(25.0, w):
        return None
    length = feature_size(rng, max(25.0, w), min(150.0, max_len))
    h = w * float(rng.uniform(0.12, 0.45))
    e = site.embed
    wire = bd.Wire([bd.Edge.make_line((-w / 2, 0), (-w / 2, -e)), bd.Edge.make_line((-w / 2, -e), (w / 2, -e)),
                    bd.Edge.make_line((w / 2, -e), (w / 2, 0)),
                    bd.Edge.make_three_point_arc((w / 2, 0), (0, h), (-w / 2, 0))])
    face = bd.Plane.YZ * bd.Face(wire)
    solid = bd.extrude(face, length / 2, both=True)
    return FeatureSpec(FeatureKind.OTHER_RIDGE, solid, length / 2, w / 2 + bf + 0.5, bf, None,
                       {"width": w, "length": length, "height": h, "base_fillet": bf})


def _frustum(rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    bf = 0.0 if rng.random() < 0.5 else float(rng.uniform(0.5, 3.0))
    alpha = math.radians(float(rng.uniform(18.0, 60.0)))
    grow = site.embed * math.tan(alpha)
    r = feature_size(rng, 6.0, min(50.0, site.space - grow - bf - 0.5))
    if r + grow + bf + 0.5 > site.space:
        return None
    h = r * float(rng.uniform(0.2, 0.75)) / math.tan(alpha)
    h = max(h, 2.0)
    r_top = r - h * math.tan(alpha)
    if r_top < 0.2 * r:
        h = 0.8 * r / math.tan(alpha)
        r_top = r - h * math.tan(alpha)
    solid = bd.Pos(0, 0, -site.embed) * bd.Cone(r + grow, r_top, h + site.embed, align=_UP)
    return FeatureSpec(FeatureKind.OTHER_FRUSTUM, solid, 0.0, r + grow + bf, bf, None,
                       {"radius": r, "top_radius": r_top, "height": h, "side_deg": math.degrees(alpha), "base_fillet": bf})


def polygonal_prism(kind: FeatureKind, sides_choice: tuple[int, ...], p_hole: float, rng: np.random.Generator,
                    site: SiteInfo) -> FeatureSpec | None:
    """A regular polygonal prism (``sides_choice`` sides), drafted 0-5 deg, maybe holed (blind or through,
    with probability ``p_hole``) and chamfered; ``kind`` says which label it carries (square and
    pentagonal prisms are pads, hexagonal and octagonal ones bosses: see :data:`FeatureKind.BOSS_POLYGON`)."""
    bf = 0.0 if rng.random() < 0.4 else float(rng.uniform(0.5, 3.0))
    r = feature_size(rng, 4.0, min(40.0, site.space - bf - 1.0))
    if r > site.space - bf - 1.0:
        return None
    sides = int(rng.choice(sides_choice))
    h = float(np.clip(2 * r * rng.uniform(0.3, 1.6), 3.0, 70.0))
    draft = 0.0 if rng.random() < 0.4 else float(rng.uniform(0.5, 5.0))
    draft = draft_ok(r, h, draft, 0.6 * r)
    grow = site.embed * math.tan(math.radians(draft)) / math.cos(math.pi / sides)
    solid = prism(bd.Sketch() + bd.RegularPolygon(r + grow, sides), -site.embed, h + site.embed, draft)
    hole = "none"
    through = None
    ri = r * math.cos(math.pi / sides) - h * math.tan(math.radians(draft))
    if rng.random() < p_hole and ri > 3.0:
        rh = ri * float(rng.uniform(0.3, 0.6))
        if rng.random() < 0.5 or not site.through_ok:
            hole = "blind"
            depth = max(2.0, h * float(rng.uniform(0.3, 0.9)))
            solid = solid - bd.Pos(0, 0, h - depth) * bd.Cylinder(rh, depth + 1, align=_UP)
        else:
            hole = "through"
            length = h + site.thickness + 6.0
            through = bd.Pos(0, 0, h + 1.0 - length) * bd.Cylinder(rh, length, align=_UP)
    if rng.random() < 0.4:
        solid, _ = chamfer_top(solid, h, min(2.0, 0.2 * ri + 0.2)) if hole != "blind" else try_chamfer(
            solid, top_edges(solid, 0.9, h - 1e-3), min(2.0, 0.2 * ri + 0.2))
    return FeatureSpec(kind, solid, 0.0, r + grow + bf, bf, through,
                       {"radius": r, "sides": sides, "height": h, "draft_deg": draft, "hole": hole, "base_fillet": bf})


def _prism(rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    return polygonal_prism(FeatureKind.OTHER_PRISM, (3, 4, 4, 5), 0.5, rng, site)


def _ring(rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    ro = feature_size(rng, 10.0, min(60.0, site.space - 1.0))
    if ro > site.space - 1.0:
        return None
    w = float(rng.uniform(3.0, max(3.5, 0.4 * ro)))
    h = float(rng.uniform(1.5, 8.0))
    sk = bd.Sketch() + bd.Circle(ro) - bd.Circle(ro - w)
    solid = prism(sk, -site.embed, h + site.embed, 0.0)
    if rng.random() < 0.5:
        solid, _ = try_fillet(solid, top_edges(solid, 0.9, h - 1e-3), min(0.4 * w, 0.6 * h))
    return FeatureSpec(FeatureKind.OTHER_RING, solid, 0.0, ro + 0.5, 0.0, None, {"outer_r": ro, "width": w, "height": h})


_BUILDERS = {
    FeatureKind.OTHER_PAD: _pad,
    FeatureKind.OTHER_DOME: _dome,
    FeatureKind.OTHER_BUMP: _bump,
    FeatureKind.OTHER_RIDGE: _ridge,
    FeatureKind.OTHER_FRUSTUM: _frustum,
    FeatureKind.OTHER_PRISM: _prism,
    FeatureKind.OTHER_RING: _ring,
}


@kernel_safe
def build_other(kind: FeatureKind, rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    """Build a random "other" feature of ``kind`` that fits ``site``.

    Args:
        kind: one of :data:`OTHER_KINDS`.
        rng: random generator.
        site: free space, burial depth and hole permissions.

    Returns:
        The feature, or None when the site is too small or the construction failed.
    """
    return _BUILDERS[kind](rng, site)
