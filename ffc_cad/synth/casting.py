"""Builders of features that castings and forgings have and the first generator lacked: screw bosses
with gussets, hollow cored bosses, bosses carrying tapped-hole patterns, slot bosses, large bores,
bosses standing against a wall (or in the corner of two), hexagonal and octagonal bosses, eye lugs and
hinge knuckles, strongly drafted ribs, crossing, T-joined and networked ribs, stepped pads, raised
lettering and square lugs.

Every builder works in the feature's local frame (foot at z = 0, buried to z = -embed) like
:mod:`ffc_cad.synth.bosses`, so placement, fusing, labelling and the geometric label check are shared.
"""

from __future__ import annotations

import math

import build123d as bd
import numpy as np

from ffc_cad.synth.others import polygonal_prism
from ffc_cad.synth.shapes import (SiteInfo, draft_ok, feature_size, hole_tool, kernel_safe, prism, socket_sides, top_edges,
                                  try_chamfer, try_fillet)
from ffc_cad.synth.types import FeatureKind, FeatureSpec

__all__ = ["CASTING_BOSS_KINDS", "CASTING_RIB_KINDS", "CASTING_OTHER_KINDS", "build_casting", "build_wall_boss",
           "build_corner_post", "build_hub_eye"]

CASTING_BOSS_KINDS = (FeatureKind.BOSS_GUSSETED, FeatureKind.BOSS_CORED, FeatureKind.BOSS_PATTERN,
                      FeatureKind.BOSS_SLOT, FeatureKind.BOSS_BORE, FeatureKind.BOSS_POLYGON, FeatureKind.BOSS_EYE)
CASTING_RIB_KINDS = (FeatureKind.RIB_DRAFTED, FeatureKind.RIB_CROSS, FeatureKind.RIB_TEE, FeatureKind.RIB_NETWORK,
                     FeatureKind.RIB_RING)
CASTING_OTHER_KINDS = (FeatureKind.OTHER_STEPPED, FeatureKind.OTHER_GLYPH, FeatureKind.OTHER_BLOCK, FeatureKind.OTHER_LUG)

_UP = (bd.Align.CENTER, bd.Align.CENTER, bd.Align.MIN)


def _base_fillet(rng: np.random.Generator, p_none: float, hi: float) -> float:
    return 0.0 if rng.random() < p_none else float(rng.uniform(0.5, max(0.6, hi)))


def _through_tool(r: float, h: float, site: SiteInfo) -> bd.Part:
    length = h + site.thickness + 6.0 + r * r / 40.0
    return bd.Pos(0, 0, h + 1.0 - length) * bd.Cylinder(r, length, align=_UP)


def _round_top(rng: np.random.Generator, solid: bd.Part, h: float, wall: float) -> tuple[bd.Part, float]:
    if rng.random() < 0.45:
        return try_fillet(solid, top_edges(solid, 0.9, h - 1e-3), min(2.5, 0.3 * h, 0.4 * wall) * float(rng.uniform(0.3, 1)))
    return solid, 0.0


def _gusset_plate(r_in: float, length: float, h_in: float, h_out: float, t: float, embed: float) -> bd.Part:
    """A triangular web along +x from ``r_in`` (inside the boss) to ``r_in + length``, ``t`` thick."""
    tri = bd.Polygon((r_in, -embed), (r_in + length, -embed), (r_in + length, h_out), (r_in, h_in), align=None)
    return bd.extrude(bd.Plane.XZ * tri, t / 2, both=True)


def _gusseted(rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    """A screw boss braced by 2-4 triangular gussets (the classic die-cast screw boss)."""
    a = feature_size(rng, 3.0, min(16.0, 0.45 * site.space))
    length = a * float(rng.uniform(0.5, 1.6))
    bf = _base_fillet(rng, 0.4, min(2.5, 0.3 * a))
    if a + length + bf + 0.5 > site.space:
        return None
    h = float(np.clip(2 * a * rng.uniform(0.8, 2.5), 6.0, 70.0))
    draft = 0.0 if rng.random() < 0.4 else float(rng.uniform(0.5, 2.0))
    draft = draft_ok(2 * a, h, draft, 1.5 * a)
    grow = site.embed * math.tan(math.radians(draft))
    solid: bd.Part = prism(bd.Sketch() + bd.Circle(a + grow), -site.embed, h + site.embed, draft)
    n = int(rng.choice([2, 3, 4, 4]))
    t = float(np.clip(a * rng.uniform(0.25, 0.6), 1.2, 5.0))
    h_in = h * float(rng.uniform(0.45, 0.9))
    h_out = float(rng.uniform(0.5, 2.5))
    start = float(rng.uniform(0, 360))
    for i in range(n):
        web = _gusset_plate(0.6 * a, length + 0.4 * a, h_in, h_out, t, site.embed)
        solid = solid + bd.Rot(0, 0, start + 360.0 * i / n) * web
    r_top = a - h * math.tan(math.radians(draft))
    rh = r_top * float(rng.uniform(0.35, 0.6))
    depth = h * float(rng.uniform(0.5, 0.95))
    solid = solid - hole_tool(rh, h, depth)
    params = {"a": a, "height": h, "draft_deg": draft, "gussets": n, "gusset_length": length, "gusset_t": t,
              "hole_r": rh, "base_fillet": bf}
    return FeatureSpec(FeatureKind.BOSS_GUSSETED, solid, 0.0, a + length + bf + 0.3, bf, None, params)


def _cored(rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    """A hollow boss: a thin wall round a core of 0.55-0.85 of its outer diameter (cored to save metal)."""
    bf = _base_fillet(rng, 0.35, 3.0)
    a = feature_size(rng, 5.0, min(35.0, site.space - bf - 0.5))
    if a + bf + 0.5 > site.space:
        return None
    h = float(np.clip(2 * a * rng.uniform(0.4, 2.0), 5.0, 80.0))
    draft = 0.0 if rng.random() < 0.35 else float(rng.uniform(0.5, 3.0))
    ratio = float(rng.uniform(0.55, 0.85))
    draft = draft_ok(2 * a * (1 - ratio), h, draft, 2.0)
    grow = site.embed * math.tan(math.radians(draft))
    solid = prism(bd.Sketch() + bd.Circle(a + grow), -site.embed, h + site.embed, draft)
    r_top = a - h * math.tan(math.radians(draft))
    core = "through" if site.through_ok and rng.random() < 0.4 else "blind"
    sides = socket_sides(rng, 0.3) if core == "blind" else 0
    corner = 1.0 / math.cos(math.pi / sides) if sides else 1.0  # a socket's corners reach further than its flats
    rc = min(a * ratio, (r_top - 1.2) / corner)
    if rc < 1.5:
        return None
    through = None
    if core == "blind":
        solid = solid - hole_tool(rc, h, h * float(rng.uniform(0.6, 0.95)), sides, float(rng.uniform(0, 90)))
    else:
        through = _through_tool(rc, h, site)
    solid, used = _round_top(rng, solid, h, r_top - rc * corner)
    params = {"a": a, "height": h, "draft_deg": draft, "core_r": rc, "core_ratio": rc / a, "core": core,
              "core_sides": sides, "top_fillet": used, "base_fillet": bf}
    return FeatureSpec(FeatureKind.BOSS_CORED, solid, 0.0, a + grow + bf, bf, through, params)


def _pattern(rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    """A round or obround boss carrying 2-6 tapped holes on a bolt circle, maybe round a centre bore."""
    bf = _base_fillet(rng, 0.4, 3.0)
    a = feature_size(rng, 9.0, min(40.0, site.space - bf - 0.5))
    if a + bf + 0.5 > site.space:
        return None
    obround = rng.random() < 0.3
    b = a * float(rng.uniform(0.45, 0.7)) if obround else a
    h = float(np.clip(2 * b * rng.uniform(0.35, 1.5), 5.0, 60.0))
    sk = bd.Sketch() + (bd.SlotOverall(2 * a, 2 * b) if obround else bd.Circle(a))
    solid = prism(sk, -site.embed, h + site.embed)
    rt = float(np.clip(b * rng.uniform(0.12, 0.22), 1.2, 5.0))  # tapped-hole radius
    if obround:
        n = 2
        centres = [(-(a - b) - 0.0, 0.0), ((a - b), 0.0)] if a - b > 2 * rt + 1.5 else [(-0.5 * a, 0.0), (0.5 * a, 0.0)]
        bore = 0.0
    else:
        n = int(rng.integers(3, 7))
        pcd = a * float(rng.uniform(0.55, 0.72))
        start = float(rng.uniform(0, 2 * math.pi))
        centres = [(pcd * math.cos(start + 2 * math.pi * i / n), pcd * math.sin(start + 2 * math.pi * i / n))
                   for i in range(n)]
        bore = pcd - rt - 1.5 if rng.random() < 0.6 else 0.0
        bore = bore * float(rng.uniform(0.5, 0.95)) if bore > 2.0 else 0.0
    depth = min(h * float(rng.uniform(0.4, 0.9)), h - 0.5)
    for cx, cy in centres:
        solid = solid - bd.Pos(cx, cy) * hole_tool(rt, h, depth)
    through = None
    if bore > 0:
        if site.through_ok and rng.random() < 0.5:
            through = _through_tool(bore, h, site)
        else:
            solid = solid - hole_tool(bore, h, h * float(rng.uniform(0.4, 0.9)))
    solid, used = _round_top(rng, solid, h, 1.0)
    params = {"a": a, "b": b, "height": h, "holes": len(centres), "tap_r": rt, "bore_r": bore, "top_fillet": used,
              "base_fillet": bf}
    return FeatureSpec(FeatureKind.BOSS_PATTERN, solid, 0.0, a + bf, bf, through, params)


def _slot(rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    """An elongated (obround) boss, 1.8-4 times as long as wide, with a slot, two holes or none."""
    bf = _base_fillet(rng, 0.4, 2.5)
    b = feature_size(rng, 3.0, min(14.0, 0.4 * site.space))
    ratio = float(rng.uniform(1.8, 4.0))
    a = b * ratio
    if a + bf + 0.5 > site.space:
        a = site.space - bf - 0.5
        if a < 1.5 * b:
            return None
    h = float(np.clip(2 * b * rng.uniform(0.6, 2.5), 4.0, 60.0))
    draft = 0.0 if rng.random() < 0.4 else float(rng.uniform(0.5, 3.0))
    draft = draft_ok(2 * b, h, draft, 1.2 * b)
    grow = site.embed * math.tan(math.radians(draft))
    solid = prism(bd.Sketch() + bd.SlotOverall(2 * (a + grow), 2 * (b + grow)), -site.embed, h + site.embed, draft)
    b_top = b - h * math.tan(math.radians(draft))
    hole = str(rng.choice(["none", "slot", "two"], p=[0.3, 0.4, 0.3]))
    rh = b_top * float(rng.uniform(0.35, 0.6))
    through = None
    if hole != "none" and b_top - rh > 1.0 and rh > 1.0:
        if hole == "slot":
            span = 2 * (a - b) + 2 * rh
            tool = bd.Pos(0, 0, h - h * 0.8) * bd.extrude(bd.Sketch() + bd.SlotOverall(span, 2 * rh), h * 0.8 + 1)
            solid = solid - tool
        else:
            for x in (-(a - b), a - b):
                solid = solid - bd.Pos(x, 0) * hole_tool(rh, h, h * float(rng.uniform(0.5, 0.9)))
    else:
        hole = "none"
    solid, used = _round_top(rng, solid, h, b_top - rh if hole != "none" else b_top)
    params = {"a": a, "b": b, "height": h, "draft_deg": draft, "hole": hole, "hole_r": rh, "top_fillet": used,
              "base_fillet": bf}
    return FeatureSpec(FeatureKind.BOSS_SLOT, solid, a - b, b + grow + bf, bf, through, params)


def _bore(rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    """A bearing or cylinder boss round a large bore (50-150 mm diameter)."""
    wall = float(rng.uniform(4.0, 20.0))
    bf = _base_fillet(rng, 0.4, 4.0)
    room = site.space - wall - bf - 0.5
    if room < 25.0:
        return None
    rb = float(rng.uniform(25.0, min(75.0, room)))
    a = rb + wall
    h = float(np.clip(a * rng.uniform(0.25, 1.2), 8.0, 90.0))
    draft = 0.0 if rng.random() < 0.5 else float(rng.uniform(0.5, 2.0))
    draft = draft_ok(2 * wall, h, draft, 2.5)
    grow = site.embed * math.tan(math.radians(draft))
    solid = prism(bd.Sketch() + bd.Circle(a + grow), -site.embed, h + site.embed, draft)
    through = None
    if site.through_ok and rng.random() < 0.6:
        through = _through_tool(rb, h, site)
    else:
        solid = solid - hole_tool(rb, h, h * float(rng.uniform(0.5, 0.95)))
    solid, used = _round_top(rng, solid, h, wall)
    params = {"a": a, "bore_r": rb, "height": h, "draft_deg": draft, "through": through is not None,
              "top_fillet": used, "base_fillet": bf}
    return FeatureSpec(FeatureKind.BOSS_BORE, solid, 0.0, a + grow + bf, bf, through, params)


def _rib_bar(x0: float, x1: float, w_bottom: float, z0: float, height: float, draft: float, y: float = 0.0,
             angle: float = 0.0) -> bd.Part:
    """A straight drafted bar from ``x0`` to ``x1`` (local x), ``w_bottom`` wide at ``z0``, turned by ``angle``."""
    face = bd.Pos((x0 + x1) / 2, y) * bd.Rectangle(x1 - x0, w_bottom)
    bar = prism(face, z0, height, draft)
    return bd.Rot(0, 0, angle) * bar if angle else bar


def _rib_section(rng: np.random.Generator, site: SiteInfo, max_draft: float) -> tuple[float, float, float, float]:
    """Thickness at the foot, height, draft and top width of a rib whose top stays >= ~1 mm wide."""
    draft = 0.0 if rng.random() < 0.2 else float(rng.uniform(0.5, max_draft))
    t = float(rng.uniform(2.0, 10.0 if draft > 3.0 else 6.0))
    h = float(np.clip(t * rng.uniform(1.5, 6.0), 4.0, 45.0))
    tt = max(1.0, 0.25 * t)
    if draft > 0:
        h_max = (t - tt) / (2 * math.tan(math.radians(draft)))
        if h > h_max:
            if h_max >= max(1.5 * t, 4.0):
                h = float(rng.uniform(max(1.5 * t, 4.0), h_max))
            else:
                draft = draft_ok(t, h, draft, tt)
    return t, h, draft, t - 2 * h * math.tan(math.radians(draft))


def _drafted_rib(rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    """A straight rib with draft up to 8 deg (molding practice) and a flat or round ridge."""
    t, h, draft, top = _rib_section(rng, site, 8.0)
    bf = _base_fillet(rng, 0.35, min(3.0, 0.8 * t))
    length = feature_size(rng, max(15.0, 3 * h, 5 * t), min(160.0, 2 * (site.space - t - bf - 1)))
    if length / 2 + t / 2 + bf + 0.5 > site.space or length < max(15.0, 5 * t):
        return None
    grow = site.embed * math.tan(math.radians(draft))
    solid = _rib_bar(-length / 2, length / 2, t + 2 * grow, -site.embed, h + site.embed, draft)
    ridge = "flat"
    if rng.random() < 0.5 and top > 1.2:
        solid, used = try_fillet(solid, top_edges(solid, 0.5, 0.5 * h), top * float(rng.uniform(0.25, 0.48)), 2)
        ridge = "round" if used > 0 else "flat"
    params = {"length": length, "thickness": t, "top_width": top, "height": h, "draft_deg": draft, "ridge": ridge,
              "base_fillet": bf}
    return FeatureSpec(FeatureKind.RIB_DRAFTED, solid, length / 2, t / 2 + grow + bf + 0.5, bf, None, params)


def _ring_rib(rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    """An open ring wall (C-shaped, 200-320 deg round), drafted to 4 deg: a circumferential rib round a
    bore or a seat; thin against its radius (radius >= 3 x thickness), so it is no cored boss."""
    t, h, draft, top = _rib_section(rng, site, 4.0)
    bf = _base_fillet(rng, 0.4, min(2.5, 0.6 * t))
    r_max = site.space - t / 2 - bf - 1.0
    r_min = max(8.0, 3.0 * t, 0.6 * h)
    if r_max < r_min:
        return None
    r = feature_size(rng, r_min, min(r_max, 70.0))
    sweep = float(rng.uniform(200.0, 320.0))
    grow = site.embed * math.tan(math.radians(draft))
    ro, ri = r + t / 2 + grow, r - t / 2 - grow
    gap = math.radians(360.0 - sweep)
    # the gap: a wedge from the centre, symmetric about +x
    far = 2.0 * ro + 5.0
    wedge = bd.Polygon((0, 0), (far * math.cos(gap / 2), far * math.sin(gap / 2)),
                       (far * math.cos(gap / 2), -far * math.sin(gap / 2)), align=None)
    sk = bd.Sketch() + bd.Circle(ro)
    sk = sk - bd.Circle(ri) - wedge
    solid = prism(sk, -site.embed, h + site.embed, draft)
    ridge = "flat"
    if rng.random() < 0.45 and top > 1.2:
        solid, used = try_fillet(solid, top_edges(solid, 0.5, 0.5 * h), top * float(rng.uniform(0.25, 0.45)), 2)
        ridge = "round" if used > 0 else "flat"
    params = {"radius": r, "thickness": t, "top_width": top, "height": h, "sweep_deg": sweep, "draft_deg": draft,
              "ridge": ridge, "base_fillet": bf}
    return FeatureSpec(FeatureKind.RIB_RING, solid, 0.0, ro + bf + 0.5, bf, None, params)


def _joined_ribs(kind: FeatureKind, rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    """Ribs that meet: a cross (X or +), a T, or a network of 2-3 parallel ribs tied by a cross rib."""
    t, h, draft, _top = _rib_section(rng, site, 4.0)
    bf = _base_fillet(rng, 0.4, min(2.5, 0.6 * t))
    half = min(80.0, site.space - t - bf - 1.0)
    if half < max(12.0, 3 * t):
        return None
    # the crossing bars widen the footprint: the main bar takes at most ~60 % of the room
    l1 = 2 * feature_size(rng, max(12.0, 3 * t), max(max(12.0, 3 * t), 0.6 * half))
    grow = site.embed * math.tan(math.radians(draft))
    w = t + 2 * grow
    z0, hz = -site.embed, h + site.embed
    bars = [_rib_bar(-l1 / 2, l1 / 2, w, z0, hz, draft)]
    if kind is FeatureKind.RIB_CROSS:
        ang = float(rng.uniform(55, 90)) * (1 if rng.random() < 0.5 else -1)
        l2 = l1 * float(rng.uniform(0.4, 1.0))
        off = l1 * float(rng.uniform(-0.25, 0.25))
        bars.append(bd.Pos(off, 0) * _rib_bar(-l2 / 2, l2 / 2, w, z0, hz, draft, angle=ang))
        radius = l2 / 2 * abs(math.sin(math.radians(ang))) + w
    elif kind is FeatureKind.RIB_TEE:
        l2 = l1 * float(rng.uniform(0.3, 0.8))
        off = l1 * float(rng.uniform(-0.3, 0.3))
        side = 1.0 if rng.random() < 0.5 else -1.0
        bars.append(bd.Pos(off, 0) * _rib_bar(0.0, l2, w, z0, hz, draft, angle=90.0 * side))
        radius = l2 + w
    else:  # network: parallel ribs at a pitch, tied by one or two cross ribs
        n = int(rng.integers(2, 4))
        pitch = float(rng.uniform(max(4 * t, 10.0), max(4 * t + 1, 0.3 * l1)))
        bars = [_rib_bar(-l1 / 2, l1 / 2, w, z0, hz, draft, y=pitch * (i - (n - 1) / 2)) for i in range(n)]
        span = pitch * (n - 1)
        for x in ([0.0] if rng.random() < 0.5 else [-0.3 * l1, 0.3 * l1]):
            bars.append(bd.Pos(x, 0) * _rib_bar(-span / 2 - w / 2, span / 2 + w / 2, w, z0, hz, draft, angle=90.0))
        radius = span / 2 + w
    solid = bars[0]
    for b in bars[1:]:
        solid = solid + b
    radius = max(radius, w / 2) + bf + 0.5
    if l1 / 2 + radius > site.space:
        return None
    params = {"length": l1, "thickness": t, "height": h, "draft_deg": draft, "bars": len(bars), "base_fillet": bf}
    return FeatureSpec(kind, solid, l1 / 2, radius, bf, None, params)


def _stepped(rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    """A pad of 2-3 low stacked steps, each smaller than the one below (a machining pad, a seat)."""
    bf = _base_fillet(rng, 0.5, 2.0)
    r = feature_size(rng, 9.0, min(60.0, site.space - bf - 0.5))
    if r + bf + 0.5 > site.space:
        return None
    shape = str(rng.choice(["circle", "rrect", "ellipse"]))
    ang = float(rng.uniform(0.3, 1.2))
    e = float(rng.uniform(0.45, 0.9))
    steps = int(rng.integers(2, 4))
    z = -site.embed
    solid = None
    height = 0.0
    scale = 1.0
    for i in range(steps):
        dz = float(rng.uniform(1.0, max(1.2, min(6.0, 0.18 * r))))
        rr = r * scale
        if shape == "circle":
            sk = bd.Sketch() + bd.Circle(rr)
        elif shape == "ellipse":
            sk = bd.Sketch() + bd.Ellipse(rr, rr * e)
        else:
            l, w = 2 * rr * math.cos(ang), 2 * rr * math.sin(ang)
            sk = bd.Sketch() + bd.RectangleRounded(l, w, 0.2 * min(l, w))
        top = height + dz
        block = prism(sk, z, top - z)
        solid = block if solid is None else solid + block
        z, height = height - 0.5, top
        scale *= float(rng.uniform(0.45, 0.8))
    params = {"shape": shape, "size": r, "steps": steps, "height": height, "base_fillet": bf}
    return FeatureSpec(FeatureKind.OTHER_STEPPED, solid, 0.0, r + bf + 0.3, bf, None, params)


def _side_holes(rng: np.random.Generator, solid: bd.Part, xs: list[float], z: float, r: float, half_w: float,
                width: float) -> bd.Part:
    """Holes of radius ``r`` drilled square into a block's long sides at height ``z``, at ``xs`` along it:
    blind from one side (depth 0.3-0.45 of ``width``), blind from both, or through the block."""
    mode = int(rng.integers(3))
    depth = width * float(rng.uniform(0.3, 0.45)) if mode < 2 else width + 2.0
    for x in xs:
        solid = solid - bd.Pos(x, -half_w, z) * bd.Rot(90, 0, 0) * hole_tool(r, 0.0, depth)
        if mode == 1:
            solid = solid - bd.Pos(x, half_w, z) * bd.Rot(-90, 0, 0) * hole_tool(r, 0.0, depth)
    return solid


def _block_outline(length: float, w: float, corner: float, tongue: int) -> bd.Sketch:
    """A block's plan: a rounded rectangle ``length`` by ``w`` (corner radius ``corner``), or with
    ``tongue`` = +1 / -1 one end at +x / -x fully rounded (a semicircle of radius ``w / 2``)."""
    if tongue == 0:
        return bd.Sketch() + bd.RectangleRounded(length, w, corner)
    straight = length - w / 2
    sketch = bd.Sketch() + [bd.Pos(-tongue * w / 4, 0) * bd.Rectangle(straight, w),
                            bd.Pos(tongue * (length / 2 - w / 2), 0) * bd.Circle(w / 2)]
    far = sorted(sketch.vertices(), key=lambda v: tongue * v.X)[:2]  # the square end's corners
    return bd.fillet(far, corner)


def _block(rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    """A mounting block: a rounded rectangle 1.2-3 times as long as wide, standing 0.3-1.2 times its width,
    drafted 0-3 deg, carrying a row or grid of 2-6 drilled holes from its top; a third of them are clevis
    blocks, a U-slot across the middle and a cross bore through both cheeks. A third of the others are
    tongue blocks, one end fully rounded (a half disc of the block's width; one row of holes), a third
    have a sloped (wedge) top falling along the length to 0.3-0.8 of the height, drilled square to the
    slope, and 40 % of the square-ended ones carry holes drilled into a long side (cast brackets and
    covers carry such blocks: they are pads, not bosses, however many holes they have, wherever they are
    drilled and whether an end is round: the round end goes half round, about no hole)."""
    bf = _base_fillet(rng, 0.4, 2.5)
    w = feature_size(rng, 8.0, min(45.0, 0.9 * site.space))
    length = w * float(rng.uniform(1.2, 3.0))
    half = (length - w) / 2
    radius = w / math.sqrt(2) + bf + 0.5
    if half + radius > site.space:
        return None
    h = float(np.clip(w * rng.uniform(0.3, 1.2), 4.0, 60.0))
    draft = 0.0 if rng.random() < 0.5 else float(rng.uniform(0.5, 3.0))
    draft = draft_ok(w, h, draft, 0.6 * w)
    grow = site.embed * math.tan(math.radians(draft))
    corner = w * float(rng.uniform(0.05, 0.25))
    clevis = h >= 8.0 and rng.random() < 0.35
    tongue = 0 if clevis or rng.random() >= 1 / 3 else int(rng.choice([-1, 1]))
    solid = prism(_block_outline(length + 2 * grow, w + 2 * grow, corner + grow, tongue), -site.embed,
                  h + site.embed, draft)
    shrink = h * math.tan(math.radians(draft))
    top_l, top_w = length - 2 * shrink, w - 2 * shrink
    rt = float(np.clip(top_w * rng.uniform(0.08, 0.15), 1.0, 5.0))
    wedge = not clevis and h >= 6.0 and rng.random() < 1 / 3
    h_low, slope = h, 0.0
    slot = 0.0
    if clevis:
        slot = top_l * float(rng.uniform(0.25, 0.4))
        depth = h * float(rng.uniform(0.4, 0.7))
        solid = solid - bd.Pos(0, 0, h - depth) * bd.Box(slot, 3 * w, depth + 1.0, align=_UP)
        rc = min(0.3 * depth, 0.3 * top_w)
        solid = solid - bd.Pos(0, 0, h - depth / 2) * bd.Rot(0, 90, 0) * bd.Cylinder(rc, 3 * length)
        cheek = (top_l - slot) / 2
        xs = [-(slot + cheek) / 2, (slot + cheek) / 2] if cheek > 2 * rt + 2.0 else []
        ys = [0.0]
    else:
        n = int(rng.integers(2, 4))
        pitch = (top_l - 2 * rt - 3.0) / max(n - 1, 1)
        xs = [pitch * (i - (n - 1) / 2) for i in range(n)] if pitch > 2 * rt + 1.0 else []
        two_rows = not tongue and top_w > 4 * rt + 5.0 and rng.random() < 0.4
        ys = [-(top_w / 4), top_w / 4] if two_rows else [0.0]
    if wedge:
        h_low = max(3.0, h * float(rng.uniform(0.3, 0.8)))
        slope = math.atan((h - h_low) / top_l)
        zc = (h + h_low) / 2  # the cut plane passes over the middle of the top at this height
        big = 4 * (length + w + h)
        solid = solid - bd.Pos(0, 0, zc) * bd.Rot(0, math.degrees(slope), 0) * bd.Box(big, big, big, align=_UP)
    # side holes only where both long sides are flat along the whole row
    side = not clevis and not tongue and rng.random() < 0.4
    side_only = side and rng.random() < 0.5
    # measured square to the (sloped) top, a blind hole stops above the foot at the low end
    hole_depth = min(h * float(rng.uniform(0.4, 0.9)), h_low - 0.5) * math.cos(slope)
    n_side = 0
    if side:
        z = 0.5 * h_low
        rs = float(np.clip(min(0.3 * h_low, 0.15 * top_w) * rng.uniform(0.6, 1.0), 1.0, 5.0))
        n_side = int(rng.integers(1, 4))
        pitch = (top_l - 2 * rs - 3.0) / max(n_side - 1, 1)
        if rs < 0.5 * h_low - 0.8 and (n_side == 1 or pitch > 2 * rs + 1.0):
            half_w = w / 2 - z * math.tan(math.radians(draft))
            sx = [pitch * (i - (n_side - 1) / 2) for i in range(n_side)] if n_side > 1 else [0.0]
            solid = _side_holes(rng, solid, sx, z, rs, half_w, top_w)
        else:
            n_side = 0
    if side_only and n_side > 0:
        xs = []  # drilled from the sides only (decided once the side holes fit, so a block keeps holes)
    for x in xs:
        for y in ys:
            z_top = (h + h_low) / 2 - x * math.tan(slope)
            solid = solid - bd.Pos(x, y, z_top) * bd.Rot(0, math.degrees(slope), 0) * hole_tool(rt, 0.0, hole_depth)
    used = 0.0
    if not clevis and not wedge:
        solid, used = _round_top(rng, solid, h, 1.0)
    params = {"length": length, "width": w, "height": h, "draft_deg": draft, "holes": len(xs) * len(ys),
              "hole_r": rt, "clevis": clevis, "slot": slot, "top_fillet": used, "base_fillet": bf,
              "low_height": h_low, "slope_deg": math.degrees(slope), "side_holes": n_side, "tongue": tongue}
    return FeatureSpec(FeatureKind.OTHER_BLOCK, solid, half, radius, bf, None, params)


def _tangent_point(px: float, pz: float, zc: float, r: float) -> tuple[float, float]:
    """Where the line from (px, pz), outside the circle of radius ``r`` about (0, zc), touches it on the
    side away from the axis (the outer flank of an eye lug)."""
    vx, vz = px, pz - zc
    d = math.hypot(vx, vz)
    alpha = math.acos(min(1.0, r / d))
    base = math.atan2(vz, vx)
    cands = [(r * math.cos(base + s * alpha), zc + r * math.sin(base + s * alpha)) for s in (1.0, -1.0)]
    return max(cands, key=lambda q: abs(q[0]))


def _lug_web(b_foot: float, top_pts: list[tuple[float, float]], t: float, embed: float) -> bd.Part:
    """A web in the local XZ plane, ``t`` thick along y: from the buried foot (half-width ``b_foot``) up
    to the polygon ``top_pts`` (x, z), listed from +x to -x."""
    pts = [(-b_foot, -embed), (b_foot, -embed), (b_foot, 0.0)] + top_pts + [(-b_foot, 0.0)]
    return bd.extrude(bd.Plane.XZ * bd.Polygon(*pts, align=None), t / 2, both=True)


def _cross_bore(r: float, zc: float, t: float) -> bd.Part:
    """A pin bore of radius ``r`` along y at height ``zc``, through a web ``t`` thick."""
    return bd.Pos(0, 0, zc) * bd.Rot(90, 0, 0) * bd.Cylinder(r, t + 4.0)


def _eye(rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    """An eye lug or hinge knuckle: a round end of radius R about a pin bore that runs across the lug,
    parallel to the surface, on a web whose flanks run tangent from the foot to the eye; from thin lugs
    (0.6 R thick) to knuckles (2.5 R). The wall goes round the bore's own axis, so the meshing rule's
    rings fit it: a boss (the real development set's bored-protrusion rule)."""
    bf = _base_fillet(rng, 0.4, 2.5)
    big = feature_size(rng, 3.0, min(28.0, 0.8 * site.space))
    t = big * float(rng.uniform(0.6, 2.5))
    b_foot = big * float(rng.uniform(1.0, 1.5))
    radius = math.hypot(b_foot, t / 2) + bf + 0.3
    if radius > site.space:
        return None
    rb = big * float(rng.uniform(0.35, 0.65))
    # the bore stays clear of the surface, and a low (knuckle) eye stays within the buried depth
    zc = max(big * float(rng.uniform(0.6, 2.5)), rb + 1.5, big - 0.8 * site.embed)
    tr = _tangent_point(b_foot, 0.0, zc, big)
    solid = _lug_web(b_foot, [tr, (-tr[0], tr[1])], t, site.embed)
    solid = solid + bd.Pos(0, 0, zc) * bd.Rot(90, 0, 0) * bd.Cylinder(big, t)
    solid = solid - _cross_bore(rb, zc, t)
    used = 0.0
    if rng.random() < 0.4:  # round the eye's rims (the edges round the flat sides)
        rims = [e for e in solid.edges() if e.center().Z > zc - 0.2 * big and abs(abs(e.center().Y) - t / 2) < 1e-3
                and e.length > 0.5 * big]
        solid, used = try_fillet(solid, rims, min(2.0, 0.2 * t, 0.3 * (big - rb)) * float(rng.uniform(0.4, 1.0)))
    params = {"eye_r": big, "pin_r": rb, "pin_height": zc, "thickness": t, "foot_half_width": b_foot,
              "rim_fillet": used, "base_fillet": bf}
    return FeatureSpec(FeatureKind.BOSS_EYE, solid, 0.0, radius, bf, None, params)


def _lug(rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    """A square lug: a flat-topped web standing out of the surface, its flanks drafted 0-8 deg, its top
    level or (35 %) ramped across its width, with a cross bore (60 %) or without; no wall goes round the
    bore, so it is a pad, not a boss (stop lugs, wedge lugs, square hinge lugs)."""
    bf = _base_fillet(rng, 0.4, 2.5)
    b_foot = feature_size(rng, 3.0, min(30.0, 0.8 * site.space))
    t = b_foot * float(rng.uniform(0.7, 1.8))  # 2-3 x as long as thick at most: thinner, it is a short rib
    radius = math.hypot(b_foot, t / 2) + bf + 0.3
    if radius > site.space:
        return None
    h = float(np.clip(2 * b_foot * rng.uniform(0.4, 1.3), 3.0, 70.0))
    draft = 0.0 if rng.random() < 0.4 else float(rng.uniform(0.5, 8.0))
    draft = draft_ok(2 * b_foot, h, draft, 1.0 * b_foot)
    b_top = b_foot - h * math.tan(math.radians(draft))
    # a ramped lug (stop and wedge lugs): the top falls across its width to 0.4-0.85 of the height
    low = h * float(rng.uniform(0.4, 0.85)) if rng.random() < 0.35 else h
    solid = _lug_web(b_foot, [(b_top, low), (-b_top, h)], t, site.embed)
    rb = min(b_top, low / 2) * float(rng.uniform(0.3, 0.55))
    bored = rng.random() < 0.6 and rb >= 1.0 and min(b_top, low / 2) - rb >= 1.2
    zc = 0.0
    if bored:
        zc = float(rng.uniform(rb + 1.2, low - rb - 1.2)) if low - 2 * rb > 2.4 else low / 2
        solid = solid - _cross_bore(rb, zc, t)
    used = 0.0
    if rng.random() < 0.4:  # break the top's edges, never so much that the top turns round
        solid, used = try_chamfer(solid, top_edges(solid, 0.9 if low == h else 0.5, low - 1e-3),
                                  min(1.5, 0.15 * t, 0.15 * b_top))
    params = {"foot_half_width": b_foot, "top_half_width": b_top, "height": h, "low_height": low, "thickness": t,
              "draft_deg": draft, "bore_r": rb if bored else 0.0, "bore_height": zc, "top_chamfer": used,
              "base_fillet": bf}
    return FeatureSpec(FeatureKind.OTHER_LUG, solid, 0.0, radius, bf, None, params)


def _polygon_boss(rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    """A hexagonal or octagonal boss (a nut or bolt-head seat), holed most of the time: its wall goes round
    one axis, close enough to a circle (flats at 0.87 or 0.92 of the corners) for the boss rule's rings."""
    return polygonal_prism(FeatureKind.BOSS_POLYGON, (6, 6, 8), 0.7, rng, site)


#: block letters and simple logos drawn as strokes on a unit grid (x, y in [0, 1])
_GLYPHS: dict[str, list[tuple[tuple[float, float], tuple[float, float]]]] = {
    "E": [((0, 0), (0, 1)), ((0, 1), (0.8, 1)), ((0, 0.5), (0.6, 0.5)), ((0, 0), (0.8, 0))],
    "F": [((0, 0), (0, 1)), ((0, 1), (0.8, 1)), ((0, 0.5), (0.6, 0.5))],
    "H": [((0, 0), (0, 1)), ((0.8, 0), (0.8, 1)), ((0, 0.5), (0.8, 0.5))],
    "L": [((0, 0), (0, 1)), ((0, 0), (0.75, 0))],
    "T": [((0.4, 0), (0.4, 1)), ((0, 1), (0.8, 1))],
    "Z": [((0, 1), (0.8, 1)), ((0.8, 1), (0, 0)), ((0, 0), (0.8, 0))],
    "N": [((0, 0), (0, 1)), ((0, 1), (0.8, 0)), ((0.8, 0), (0.8, 1))],
    "A": [((0, 0), (0.4, 1)), ((0.4, 1), (0.8, 0)), ((0.2, 0.45), (0.6, 0.45))],
    "arrow": [((0, 0.5), (1, 0.5)), ((1, 0.5), (0.7, 0.8)), ((1, 0.5), (0.7, 0.2))],
    "star": [((0.5, 0), (0.5, 1)), ((0, 0.5), (1, 0.5)), ((0.15, 0.15), (0.85, 0.85)), ((0.15, 0.85), (0.85, 0.15))],
}


def _glyph(rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    """A raised block letter or logo: strokes 1.5-5 mm wide, 0.6-3 mm high (cast-in marking)."""
    name = str(rng.choice(sorted(_GLYPHS)))
    size = feature_size(rng, 10.0, min(45.0, 1.3 * (site.space - 1.0)))
    stroke = float(np.clip(size * rng.uniform(0.08, 0.18), 1.5, 5.0))
    h = float(rng.uniform(0.6, 3.0))
    pts = _GLYPHS[name]
    solid = None
    for (x0, y0), (x1, y1) in pts:
        p0 = np.array([x0 - 0.45, y0 - 0.5]) * size
        p1 = np.array([x1 - 0.45, y1 - 0.5]) * size
        d = p1 - p0
        ln = float(np.linalg.norm(d)) + stroke
        ang = math.degrees(math.atan2(d[1], d[0]))
        mid = (p0 + p1) / 2
        bar = bd.Pos(float(mid[0]), float(mid[1]), -site.embed) * bd.Rot(0, 0, ang) * bd.extrude(
            bd.Rectangle(ln, stroke), h + site.embed)
        solid = bar if solid is None else solid + bar
    reach = float(np.max(np.abs(np.array([q for seg in pts for q in seg]) - [0.45, 0.5]))) * size * math.sqrt(2)
    radius = reach + stroke + 0.5
    if radius > site.space:
        return None
    params = {"glyph": name, "size": size, "stroke": stroke, "height": h, "base_fillet": 0.0}
    return FeatureSpec(FeatureKind.OTHER_GLYPH, solid, 0.0, radius, 0.0, None, params)


@kernel_safe
def build_casting(kind: FeatureKind, rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    """Build a random casting feature of ``kind`` that fits ``site``.

    Args:
        kind: one of :data:`CASTING_BOSS_KINDS`, :data:`CASTING_RIB_KINDS`, :data:`CASTING_OTHER_KINDS`.
        rng: random generator.
        site: free space, burial depth and hole permissions at the site.

    Returns:
        The feature, or None when the site is too small or the construction failed.
    """
    if kind in (FeatureKind.RIB_CROSS, FeatureKind.RIB_TEE, FeatureKind.RIB_NETWORK):
        return _joined_ribs(kind, rng, site)
    return _BUILDERS[kind](rng, site)


@kernel_safe
def build_wall_boss(rng: np.random.Generator, site: SiteInfo, max_height: float) -> FeatureSpec | None:
    """A round boss that will stand against a wall (or in a corner): the caller places its axis closer to
    the wall than its radius, so the boss merges into the wall.

    Args:
        rng: random generator.
        site: burial depth and hole permissions (``space`` bounds the radius).
        max_height: the wall's height above the surface (the boss stays 1 mm lower).

    Returns:
        The feature, or None when there is no room.
    """
    a = feature_size(rng, 4.0, min(18.0, site.space))
    h = float(np.clip(2 * a * rng.uniform(0.8, 3.0), 5.0, max_height - 1.0))
    if h < 5.0 or a < 3.0:
        return None
    draft = 0.0 if rng.random() < 0.4 else float(rng.uniform(0.5, 2.0))
    draft = draft_ok(2 * a, h, draft, 1.5 * a)
    grow = site.embed * math.tan(math.radians(draft))
    solid = prism(bd.Sketch() + bd.Circle(a + grow), -site.embed, h + site.embed, draft)
    r_top = a - h * math.tan(math.radians(draft))
    hole = str(rng.choice(["none", "blind", "cored"], p=[0.25, 0.5, 0.25]))
    rh = r_top * (float(rng.uniform(0.3, 0.55)) if hole == "blind" else float(rng.uniform(0.6, 0.8)))
    if hole != "none" and r_top - rh > 1.0 and rh > 1.0:
        solid = solid - hole_tool(rh, h, h * float(rng.uniform(0.5, 0.9)))
    else:
        hole, rh = "none", 0.0
    solid, used = _round_top(rng, solid, h, r_top - rh)
    params = {"a": a, "height": h, "draft_deg": draft, "hole": hole, "hole_r": rh, "top_fillet": used,
              "base_fillet": 0.0}
    return FeatureSpec(FeatureKind.BOSS_WALL, solid, 0.0, a + grow, 0.0, None, params)


@kernel_safe
def build_corner_post(rng: np.random.Generator, site: SiteInfo, max_height: float, wall: float,
                      mirror: bool) -> FeatureSpec | None:
    """A screw post in the corner of two walls, as moulded and cast boxes have: square in section, its
    free vertical edge rounded, sunk into both walls, a blind pilot hole down its middle.

    The local frame has its origin on the corner line, +x into the room along the first wall's inward
    normal and +y (or -y when ``mirror``) along the second's.

    Args:
        rng: random generator.
        site: burial depth (``space`` bounds the post's side).
        max_height: the walls' height above the surface (the post stays at least 1 mm lower).
        wall: the walls' thickness (the post sinks into each by less than this).
        mirror: build towards -y.

    Returns:
        The feature, or None when there is no room.
    """
    s = feature_size(rng, 3.0, min(14.0, site.space))
    h = float(rng.uniform(0.45, 1.0)) * (max_height - 1.0)
    if h < 4.0 or h < 0.8 * s:
        return None
    e = wall * float(rng.uniform(0.3, 0.7))  # sunk into the walls
    rc = s * float(rng.uniform(0.3, 0.95))
    sy = -1.0 if mirror else 1.0
    box = bd.Pos((s - e) / 2, sy * (s - e) / 2, (h - site.embed) / 2) * bd.Box(s + e, s + e, h + site.embed)
    free = [ed for ed in box.edges().filter_by(bd.Axis.Z)
            if abs(ed.center().X - s) < 1e-6 and abs(ed.center().Y - sy * s) < 1e-6]
    solid, used = try_fillet(box, free, rc)
    if used == 0.0:
        return None
    # the hole goes down the rounded edge's own axis when the round is large, else the square's middle
    q = s - used if used >= s / 2 else s / 2
    clear = used if used >= s / 2 else s / 2
    rh = clear * float(rng.uniform(0.3, 0.55))
    if rh < 0.6:
        return None
    depth = h * float(rng.uniform(0.5, 0.9))
    solid = solid - bd.Pos(q, sy * q, 0) * hole_tool(rh, h, depth)
    if rng.random() < 0.3:  # a lead-in chamfer on the hole
        rim = [ed for ed in solid.edges() if abs(ed.center().Z - h) < 1e-6 and ed.geom_type == bd.GeomType.CIRCLE
               and ed.radius < rh + 1e-6]
        solid, _ = try_chamfer(solid, rim, min(0.5, 0.3 * (clear - rh)))
    params = {"side": s, "height": h, "sunk": e, "edge_r": used, "hole_r": rh, "hole_depth": depth, "hole_at": q,
              "mirror": mirror, "base_fillet": 0.0}
    return FeatureSpec(FeatureKind.BOSS_POST, solid, 0.0, s / math.sqrt(2) + 0.5, 0.0, None, params)


@kernel_safe
def build_hub_eye(rng: np.random.Generator, hub_r: float, arm: float, embed: float) -> FeatureSpec | None:
    """The eye at an arm's end, as on crank arms, link rods and levers: a ring coaxial with the hub,
    standing proud of the arm, about a bore through the hub. Wider than the hub, it stands proud on both
    sides and the arm runs into its wall; narrower, it is a boss on the hub's face. The local frame has
    its origin on the hub's axis in the arm's top face; the arm's far face is at z = -``arm``.

    Args:
        rng: random generator.
        hub_r: the hub's radius.
        arm: the arm's thickness at the hub.
        embed: burial depth of a ring that stays on the top face.

    Returns:
        The feature (its bore is the through-hole tool), or None when there is no room.
    """
    # never within 6 % of the hub's radius: two coincident walls would fuse ambiguously
    wide = rng.random() < 0.6
    ratio = float(rng.uniform(1.06, 1.45)) if wide else float(rng.uniform(0.6, 0.94))
    big = hub_r * ratio
    up = arm * float(rng.uniform(0.08, 0.6))
    down = arm * float(rng.uniform(0.08, 0.6)) if wide else 0.0
    up, down = max(up, 1.0), (max(down, 1.0) if wide else 0.0)
    z0 = -arm - down if wide else -embed
    solid = bd.Pos(0, 0, z0) * bd.Cylinder(big, up - z0, align=_UP)
    rim_used = 0.0
    if rng.random() < 0.5:  # break the outer rims: a chamfer or a round
        rims = [ed for ed in solid.edges() if ed.geom_type == bd.GeomType.CIRCLE
                and (abs(ed.center().Z - up) < 1e-6 or (wide and abs(ed.center().Z - z0) < 1e-6))]
        size = min(0.7 * up, 0.7 * down if wide else math.inf, 0.25 * big, 5.0) * float(rng.uniform(0.4, 1.0))
        if rng.random() < 0.5:
            solid, rim_used = try_chamfer(solid, rims, size)
        else:
            solid, rim_used = try_fillet(solid, rims, size)
    rb = big * float(rng.uniform(0.3, 0.62))
    if big - rb < 2.0:
        return None
    length = up - z0 + arm + 4.0
    bore = bd.Pos(0, 0, up + 1.0 - length) * bd.Cylinder(rb, length, align=_UP)
    cb_r = 0.0
    if rng.random() < 0.3 and big - 1.35 * rb > 2.0:  # a counterbore from the top
        cb_r = rb * float(rng.uniform(1.2, min(1.6, (big - 2.0) / rb)))
        cb_d = (up + arm) * float(rng.uniform(0.15, 0.35))
        bore = bore + hole_tool(cb_r, up, cb_d)
    bf = _base_fillet(rng, 0.5, min(3.0, 0.5 * arm))
    params = {"hub_r": hub_r, "eye_r": big, "wide": wide, "proud_top": up, "proud_bottom": down, "arm": arm,
              "bore_r": rb, "counterbore_r": cb_r, "rim": rim_used, "base_fillet": bf}
    return FeatureSpec(FeatureKind.BOSS_HUB, solid, 0.0, big + bf + 0.3, bf, bore, params)


_BUILDERS = {
    FeatureKind.BOSS_GUSSETED: _gusseted,
    FeatureKind.BOSS_CORED: _cored,
    FeatureKind.BOSS_PATTERN: _pattern,
    FeatureKind.BOSS_SLOT: _slot,
    FeatureKind.BOSS_BORE: _bore,
    FeatureKind.RIB_DRAFTED: _drafted_rib,
    FeatureKind.RIB_RING: _ring_rib,
    FeatureKind.OTHER_STEPPED: _stepped,
    FeatureKind.OTHER_GLYPH: _glyph,
    FeatureKind.OTHER_BLOCK: _block,
    FeatureKind.BOSS_POLYGON: _polygon_boss,
    FeatureKind.BOSS_EYE: _eye,
    FeatureKind.OTHER_LUG: _lug,
}
