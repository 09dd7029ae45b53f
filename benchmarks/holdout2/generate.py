#!/usr/bin/env python
"""Second independent hold-out generator of labelled cast parts (build123d), other families and ranges.

    python benchmarks/holdout2/generate.py OUT_DIR --count N --seed S

Writes OUT_DIR/PART.step + OUT_DIR/PART.features.json (ffc-features/1, labels boss/rib/other; extra keys
``kind`` and ``dims_mm`` per feature, which the CLI ignores). Same seed, same files.

It shares no code with ffc_cad/synth or benchmarks/holdout: its own base templates (round flange
disc, pipe housing with features on the outer cylinder, stepped block with bosses against the riser,
pocketed tray with bosses against the pocket walls), its own feature shapes (counterbored, spot-faced,
dome-topped and flared-foot bosses, long obround bosses, wall bosses; zig-zag, circular, radial and
strongly drafted ribs; knobs, wedges, beads, low crosses, chevrons and pocketed plateaus as "other")
and its own labelling rule: after fusing and a random rigid motion the part is written to STEP and
re-read with ffc_cad.cad.reader.load_part; a face whose sample points lie on the base solid's boundary
is a base face, any other face belongs to the feature solid it lies on (features are >= 3 mm apart,
or, for the radial ribs round a boss, touch only along their buried ends).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import time
from pathlib import Path

import numpy as np
from build123d import (Align, Box, Circle, Compound, Cone, Cylinder, Ellipse, Location, Plane, Polygon, Pos, Rectangle, Rot,
                       SlotOverall, Sphere, Torus, export_step, extrude)
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex
from OCP.BRepExtrema import BRepExtrema_DistShapeShape
from OCP.BRepMesh import BRepMesh_IncrementalMesh
from OCP.gp import gp_Pnt, gp_Quaternion, gp_Trsf, gp_Vec
from OCP.TopLoc import TopLoc_Location

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from ffc_cad.cad.reader import load_part  # noqa: E402

GAP = 3.0
UP = (Align.CENTER, Align.CENTER, Align.MIN)


class F:
    """A feature in its local frame (foot z = 0, up +z, buried to z = -emb)."""

    def __init__(self, solid, label: str, kind: str, reach: float, along: float = 0.0, **dims: float) -> None:
        self.solid, self.label, self.kind, self.reach, self.along, self.dims = solid, label, kind, reach, along, dims
        self.world = None


def ok(s) -> bool:  # noqa: ANN001
    return s is not None and s.is_valid and len(s.solids()) == 1


# ---------------------------------------------------------------- bosses
def boss_counterbore(r, emb):  # noqa: ANN001, ANN201
    h = r * 2 * r_uniform(0.6, 2.2)
    s = Pos(0, 0, -emb) * Cylinder(r, h + emb, align=UP)
    rc, rh = r * 0.7, r * 0.4
    s = s - Pos(0, 0, h - 0.3 * h) * Cylinder(rc, 0.3 * h + 1, align=UP)
    s = s - Pos(0, 0, 0.2 * h) * Cylinder(rh, 0.8 * h, align=UP)
    return F(s, "boss", "boss-counterbore", r, r=r, h=h)


def boss_spotface(r, emb):  # noqa: ANN001, ANN201
    h = r * 2 * r_uniform(0.5, 1.8)
    d = r_uniform(0.0, 3.0)
    s = Pos(0, 0, -emb) * extrude(Circle(r + emb * math.tan(math.radians(d))), h + emb, taper=d)
    s = s - Pos(0, 0, h - 0.8) * Cylinder(r * 0.75, 2, align=UP)
    s = s - Pos(0, 0, h * 0.3) * Cylinder(r * 0.3, h, align=UP)
    return F(s, "boss", "boss-spotface", r + emb * 0.1, r=r, h=h, draft=d)


def boss_dome(r, emb):  # noqa: ANN001, ANN201
    h = r * 2 * r_uniform(0.6, 2.0)
    s = Pos(0, 0, -emb) * Cylinder(r, h + emb, align=UP)
    cap = Pos(0, 0, h) * Sphere(r)
    s = s + (cap & (Pos(0, 0, h) * Cylinder(r, r * 0.35, align=UP)))
    return F(s, "boss", "boss-dome-top", r, r=r, h=h)


def boss_flared(r, emb):  # noqa: ANN001, ANN201
    h = r * 2 * r_uniform(0.8, 2.5)
    fl = r * r_uniform(1.3, 1.7)
    s = Pos(0, 0, -emb) * Cylinder(r, h + emb, align=UP)
    s = s + Pos(0, 0, -emb) * Cone(fl, r, emb + 0.25 * h, align=UP)
    s = s - Pos(0, 0, 0.3 * h) * Cylinder(0.5 * r, h, align=UP)
    return F(s, "boss", "boss-flared-foot", fl, r=r, h=h)


def boss_long(r, emb):  # noqa: ANN001, ANN201
    k = r_uniform(2.0, 5.0)
    h = 2 * r * r_uniform(0.7, 2.0)
    s = Pos(0, 0, -emb) * extrude(SlotOverall(2 * r * k, 2 * r), h + emb)
    s = s - Pos(0, 0, 0.25 * h) * extrude(SlotOverall(2 * r * k - r, r), h)
    return F(s, "boss", "boss-long-obround", r, along=r * (k - 1), r=r, h=h, k=k)


# ---------------------------------------------------------------- ribs
def rib_bar(length, w, h, emb, draft):  # noqa: ANN001, ANN201
    g = emb * math.tan(math.radians(draft))
    return Pos(0, 0, -emb) * extrude(Rectangle(length, w + 2 * g), h + emb, taper=draft)


def rib_drafted(rng, room, emb):  # noqa: ANN001, ANN201
    draft = float(rng.uniform(2.0, 7.0))
    w = float(rng.uniform(3.0, 9.0))
    hmax = (w - 1.2) / (2 * math.tan(math.radians(draft)))
    hmax = min(hmax, 38.0)
    h = float(rng.uniform(min(1.6 * w, hmax), hmax))
    length = float(rng.uniform(max(20, 2 * h), max(21, min(140, 2 * room - w))))
    return F(rib_bar(length, w, h, emb, draft), "rib", "rib-drafted-high", w / 2 + 1, along=length / 2, w=w, h=h,
             L=length, draft=draft)


def rib_zigzag(rng, room, emb):  # noqa: ANN001, ANN201
    w = float(rng.uniform(1.5, 5.0))
    h = float(rng.uniform(3 * w, 7 * w))
    seg = float(rng.uniform(15, max(16, min(45, room * 0.6))))
    amp = seg * float(rng.uniform(0.2, 0.45))
    pts = [(-1.5 * seg, 0), (-0.5 * seg, amp), (0.5 * seg, -amp), (1.5 * seg, 0)]
    s = None
    for (x0, y0), (x1, y1) in zip(pts, pts[1:]):
        ln = math.hypot(x1 - x0, y1 - y0) + w
        b = Pos((x0 + x1) / 2, (y0 + y1) / 2, -emb) * Rot(0, 0, math.degrees(math.atan2(y1 - y0, x1 - x0))) * extrude(
            Rectangle(ln, w), h + emb)
        s = b if s is None else s + b
    return F(s, "rib", "rib-zigzag", amp + w + 1, along=1.5 * seg + w, w=w, h=h, L=3 * seg)


def rib_circular(rng, room, emb):  # noqa: ANN001, ANN201
    w = float(rng.uniform(1.5, 5.0))
    rr = float(rng.uniform(12, max(13, min(60, room - w - 1))))
    h = float(rng.uniform(max(3 * w, 4), max(3 * w + 1, min(8 * w, 30))))
    s = Pos(0, 0, -emb) * (Cylinder(rr + w / 2, h + emb, align=UP) - Cylinder(rr - w / 2, h + emb + 2, align=UP))
    # an open arc (C-shaped wall), not a full ring
    s = s - Pos(rr, 0, -emb - 1) * Box(2 * rr * 0.5, 2 * rr * 0.7, h + emb + 4, align=UP)
    return F(s, "rib", "rib-circular", rr + w / 2 + 0.5, w=w, h=h, R=rr)


# ---------------------------------------------------------------- other
def other_knob(rng, room, emb):  # noqa: ANN001, ANN201
    r = float(rng.uniform(5, max(6, min(30, room))))
    s = Pos(0, 0, r * 0.2) * Sphere(r)
    s = s & (Pos(0, 0, -emb) * Cylinder(r + 1, 3 * r, align=UP))
    return F(s, "other", "other-knob", r + 0.5, r=r)


def other_wedge(rng, room, emb):  # noqa: ANN001, ANN201
    ln = float(rng.uniform(15, max(16, min(80, 1.6 * room))))
    w = float(rng.uniform(0.3, 0.8)) * ln
    hh = float(rng.uniform(3, max(4, 0.3 * ln)))
    tri = Polygon((-ln / 2, -emb), (ln / 2, -emb), (ln / 2, hh), (-ln / 2, 0.5), align=None)
    s = extrude(Plane.XZ * tri, w / 2, both=True)
    return F(s, "other", "other-wedge", math.hypot(ln / 2, w / 2) + 0.5, L=ln, w=w, h=hh)


def other_bead(rng, room, emb):  # noqa: ANN001, ANN201
    rr = float(rng.uniform(10, max(11, min(55, room - 5))))
    rm = float(rng.uniform(1.5, 4.0))
    s = Torus(rr, rm) & (Pos(0, 0, -emb) * Cylinder(rr + rm + 1, emb + rm + 1, align=UP))
    s = s + (Pos(0, 0, -emb) * (Cylinder(rr + rm * 0.9, emb, align=UP) - Cylinder(rr - rm * 0.9, emb + 1, align=UP)))
    return F(s, "other", "other-bead-ring", rr + rm + 1, R=rr, r=rm)


def other_lowcross(rng, room, emb):  # noqa: ANN001, ANN201
    ln = float(rng.uniform(15, max(16, min(70, 1.8 * room))))
    w = ln * float(rng.uniform(0.2, 0.35))
    hh = float(rng.uniform(0.8, min(3.0, 0.25 * w)))
    s = Pos(0, 0, -emb) * (extrude(Rectangle(ln, w), hh + emb) + extrude(Rectangle(w, ln), hh + emb))
    return F(s, "other", "other-low-cross", ln * 0.71 + 0.5, L=ln, w=w, h=hh)


def other_chevron(rng, room, emb):  # noqa: ANN001, ANN201
    ln = float(rng.uniform(14, max(15, min(50, 1.4 * room))))
    w = float(rng.uniform(4, 10))
    hh = float(rng.uniform(0.8, 3.0))
    a = Pos(-ln / 4, ln / 4, -emb) * Rot(0, 0, -45) * extrude(Rectangle(ln * 0.72, w), hh + emb)
    b = Pos(ln / 4, ln / 4, -emb) * Rot(0, 0, 45) * extrude(Rectangle(ln * 0.72, w), hh + emb)
    return F(a + b, "other", "other-chevron", ln * 0.75 + w, L=ln, w=w, h=hh)


def other_plateau(rng, room, emb):  # noqa: ANN001, ANN201
    a = float(rng.uniform(14, max(15, min(70, room))))
    b = a * float(rng.uniform(0.5, 1.0))
    hh = float(rng.uniform(2.0, 6.0))
    s = Pos(0, 0, -emb) * extrude(Ellipse(a, b), hh + emb)
    s = s - Pos(0, 0, hh - 1.2) * extrude(Ellipse(0.6 * a, 0.6 * b), 2)
    return F(s, "other", "other-pocketed-plateau", a + 0.5, a=a, b=b, h=hh)


def r_uniform(lo: float, hi: float) -> float:
    return float(RNG.uniform(lo, hi))


RNG = np.random.default_rng(0)  # rebound per part (the boss builders draw from it)

BOSSES = [boss_counterbore, boss_spotface, boss_dome, boss_flared, boss_long]
RIBS = [rib_drafted, rib_zigzag, rib_circular]
OTHERS = [other_knob, other_wedge, other_bead, other_lowcross, other_chevron, other_plateau]


def make_feature(rng, label: str, room: float, emb: float):  # noqa: ANN001, ANN201
    if label == "boss":
        fn = BOSSES[int(rng.integers(len(BOSSES)))]
        r = float(rng.uniform(3.0, max(3.5, min(20.0, 0.45 * room))))
        if fn is boss_long:
            r = min(r, room / 5.5)
        return fn(r, emb)
    pool = RIBS if label == "rib" else OTHERS
    return pool[int(rng.integers(len(pool)))](rng, room, emb)


# ---------------------------------------------------------------- bases and sites
class Site:
    """Where features may stand: ``pick(rng, reach, along)`` -> (origin, x, z) or None."""

    def __init__(self, name, pick, emb, room, weight, curved_r=None):  # noqa: ANN001
        self.name, self.pick, self.emb, self.room, self.weight, self.curved_r = name, pick, emb, room, weight, curved_r


def _rect_pick(x0, x1, y0, y1, z, nz=1.0):  # noqa: ANN001, ANN202
    def pick(rng, reach, along):  # noqa: ANN001, ANN202
        ext = reach + along + 3
        if x1 - x0 < 2 * ext or y1 - y0 < 2 * ext:
            return None
        p = np.array([rng.uniform(x0 + ext, x1 - ext), rng.uniform(y0 + ext, y1 - ext), z])
        return p, np.array([1.0, 0, 0]), np.array([0, 0, nz])
    return pick


def tmpl_disc(rng):  # noqa: ANN001, ANN201
    rad, t = float(rng.uniform(50, 130)), float(rng.uniform(5, 14))
    base = Pos(0, 0, -t) * Cylinder(rad, t, align=UP)

    def pick(rng, reach, along):  # noqa: ANN001, ANN202
        lim = rad - reach - along - 3
        if lim < 0:
            return None
        rr, a = lim * math.sqrt(rng.random()), rng.uniform(0, 2 * math.pi)
        return np.array([rr * math.cos(a), rr * math.sin(a), 0]), np.array([1.0, 0, 0]), np.array([0, 0, 1.0])

    def pick_bot(rng, reach, along):  # noqa: ANN001, ANN202
        got = pick(rng, reach, along)
        return None if got is None else (got[0] - np.array([0, 0, t]), got[1], -got[2])

    return "disc", base, [Site("top", pick, 0.5 * t, rad, 3), Site("bottom", pick_bot, 0.5 * t, rad, 1)], []


def tmpl_pipe(rng):  # noqa: ANN001, ANN201
    ro, w, ln = float(rng.uniform(35, 90)), float(rng.uniform(5, 11)), float(rng.uniform(90, 230))
    base = Rot(90, 0, 0) * (Cylinder(ro, ln) - Cylinder(ro - w, ln + 2))
    emb = 0.6 * w

    def pick(rng, reach, along):  # noqa: ANN001, ANN202
        if reach * reach / (2 * ro) > 0.35 * w:
            return None
        lim = ln / 2 - along - reach - 3
        if lim < 0:
            return None
        y, phi = rng.uniform(-lim, lim), rng.uniform(0, 2 * math.pi)
        n = np.array([math.sin(phi), 0, math.cos(phi)])
        return ro * n + np.array([0, y, 0]), np.array([0, 1.0, 0]), n

    return "pipe", base, [Site("outer", pick, emb, 0.5 * ln, 1, curved_r=ro)], []


def tmpl_stepped(rng):  # noqa: ANN001, ANN201
    lx, ly, t = float(rng.uniform(90, 220)), float(rng.uniform(60, 180)), float(rng.uniform(10, 30))
    hs, xs = float(rng.uniform(12, 40)), float(rng.uniform(-0.15, 0.2)) * lx
    base = Pos(0, 0, -t / 2) * Box(lx, ly, t) + Pos((xs + lx / 2) / 2, 0, hs / 2) * Box(lx / 2 - xs, ly, hs)
    lower = Site("lower", _rect_pick(-lx / 2, xs, -ly / 2, ly / 2, 0.0), 0.5 * t, (lx / 2 + xs) / 2, 1)
    upper = Site("upper", _rect_pick(xs, lx / 2, -ly / 2, ly / 2, hs), 0.5 * t, (lx / 2 - xs) / 2, 1)
    walls = [("riser", np.array([xs, 0, 0]), np.array([-1.0, 0, 0]), (-ly / 2 + 10, ly / 2 - 10), hs, "y")]
    return "stepped", base, [lower, upper], walls


def tmpl_tray(rng):  # noqa: ANN001, ANN201
    lx, ly = float(rng.uniform(90, 220)), float(rng.uniform(70, 180))
    depth, floor, wall = float(rng.uniform(15, 45)), float(rng.uniform(4, 9)), float(rng.uniform(6, 14))
    base = Pos(0, 0, -floor) * Box(lx, ly, depth + floor, align=UP)
    base = base - Box(lx - 2 * wall, ly - 2 * wall, depth + 1, align=UP)
    ix, iy = lx / 2 - wall, ly / 2 - wall
    inside = Site("floor", _rect_pick(-ix, ix, -iy, iy, 0.0), 0.5 * floor, min(ix, iy), 2)
    under = Site("under", lambda r, a, b: (lambda g: None if g is None else (g[0] - np.array([0, 0, floor]), g[1], -g[2]))(
        _rect_pick(-lx / 2, lx / 2, -ly / 2, ly / 2, 0.0)(r, a, b)), 0.5 * floor, min(lx, ly) / 2, 1)
    walls = [("wall+x", np.array([ix, 0, 0]), np.array([-1.0, 0, 0]), (-iy + 10, iy - 10), depth, "y"),
             ("wall-x", np.array([-ix, 0, 0]), np.array([1.0, 0, 0]), (-iy + 10, iy - 10), depth, "y"),
             ("wall+y", np.array([0, iy, 0]), np.array([0, -1.0, 0]), (-ix + 10, ix - 10), depth, "x")]
    return "tray", base, [inside, under], walls


TEMPLATES = [tmpl_disc, tmpl_pipe, tmpl_stepped, tmpl_tray]


# ---------------------------------------------------------------- placement, labelling, writing
def frame_loc(origin, x, z, theta):  # noqa: ANN001, ANN201
    y = np.cross(z, x)
    xr = math.cos(theta) * x + math.sin(theta) * y
    return Location(Plane(origin=tuple(map(float, origin)), x_dir=tuple(map(float, xr)), z_dir=tuple(map(float, z))))


def _dist(a, b) -> float:  # noqa: ANN001
    d = BRepExtrema_DistShapeShape(a.wrapped, b.wrapped)
    d.Perform()
    return float(d.Value()) if d.IsDone() else 0.0


def far_enough(f: F, placed: list[F]) -> bool:
    return all(_dist(f.world, g.world) >= GAP for g in placed)


def wall_boss(rng, walls, placed):  # noqa: ANN001, ANN201
    name, p0, n, (a, b), hgt, axis = walls[int(rng.integers(len(walls)))]
    r = float(rng.uniform(4.0, 14.0))
    h = float(rng.uniform(0.5, 0.92)) * hgt
    s = Pos(0, 0, -3) * Cylinder(r, h + 3, align=UP)
    if rng.random() < 0.7:
        s = s - Pos(0, 0, 0.3 * h) * Cylinder(0.45 * r, h, align=UP)
    f = F(s, "boss", "boss-against-" + ("step" if name == "riser" else "wall"), r, r=r, h=h)
    c = p0 + n * r * float(rng.uniform(0.2, 0.7))
    off = float(rng.uniform(a, b))
    c[1 if axis == "y" else 0] = off
    f.world = frame_loc(c, np.array([1.0, 0, 0]), np.array([0, 0, 1.0]), 0.0) * f.solid
    return f if far_enough(f, placed) else None


def radial_ribs(rng, site, placed):  # noqa: ANN001, ANN201
    """A boss with 3-4 ribs radiating from it (ribs touch the boss; features of two labels)."""
    r = float(rng.uniform(5, 12))
    h = r * float(rng.uniform(2.0, 4.0))
    boss = F(Pos(0, 0, -site.emb) * Cylinder(r, h + site.emb, align=UP) - Pos(0, 0, 0.3 * h) * Cylinder(0.45 * r, h, align=UP),
             "boss", "boss-hub", r, r=r, h=h)
    n, ln, w = int(rng.integers(3, 5)), float(rng.uniform(2.0, 4.0)) * r, float(rng.uniform(1.5, 0.5 * r))
    hr = h * float(rng.uniform(0.4, 0.8))
    got = site.pick(rng, r + ln + 1, 0.0)
    if got is None:
        return []
    loc = frame_loc(*got, float(rng.uniform(0, 2 * math.pi)))
    boss.world = loc * boss.solid
    ribs = []
    for i in range(n):
        bar = Pos(0.7 * r + ln / 2, 0, 0) * rib_bar(ln, w, hr, site.emb, 0.0)
        rib = F(Rot(0, 0, 360.0 * i / n) * bar, "rib", "rib-radial", 0.0, w=w, h=hr, L=ln)
        rib.world = loc * rib.solid
        ribs.append(rib)
    group = [boss] + ribs
    if not all(far_enough(g, placed) for g in group):
        return []
    return group


def _points(face, k: int = 4) -> list[tuple[float, float, float]]:  # noqa: ANN001
    loc = TopLoc_Location()
    tri = BRep_Tool.Triangulation_s(face, loc)
    surf = BRepAdaptor_Surface(face)
    if tri is None or not tri.HasUVNodes():
        u = (surf.FirstUParameter() + surf.LastUParameter()) / 2
        v = (surf.FirstVParameter() + surf.LastVParameter()) / 2
        p = surf.Value(u, v)
        return [(p.X(), p.Y(), p.Z())]
    out = []
    step = max(1, tri.NbTriangles() // k)
    for i in range(1, tri.NbTriangles() + 1, step):
        a, b, c = tri.Triangle(i).Get()
        uv = [tri.UVNode(j) for j in (a, b, c)]
        p = surf.Value(sum(q.X() for q in uv) / 3, sum(q.Y() for q in uv) / 3)
        out.append((p.X(), p.Y(), p.Z()))
    return out[:k]


def _pdist(pt, shape) -> float:  # noqa: ANN001
    d = BRepExtrema_DistShapeShape(BRepBuilderAPI_MakeVertex(gp_Pnt(*pt)).Vertex(), shape)
    d.Perform()
    return float(d.Value()) if d.IsDone() else math.inf


def label_faces(faces, base, feats, tol: float = 2e-3) -> list[int]:  # noqa: ANN001
    """-1 for a base face, else the index of the feature whose solid the face lies on (-2: none)."""
    shell = Compound(base.faces()).wrapped  # the base's boundary (distance 0 on it, not inside)
    out = []
    for fc in faces:
        pts = _points(fc)
        if pts and np.median([_pdist(p, shell) for p in pts]) < tol:
            out.append(-1)
            continue
        ds = [max(_pdist(p, f.wrapped) for p in pts) for f in feats]
        out.append(int(np.argmin(ds)) if ds and min(ds) < 0.05 else -2)
    return out


def make_part(rng, out: Path, name: str):  # noqa: ANN001, ANN201
    global RNG
    RNG = rng
    tmpl = TEMPLATES[int(rng.integers(len(TEMPLATES)))]
    kind, base, sites, walls = tmpl(rng)
    placed: list[F] = []
    weights = np.array([s.weight for s in sites], float)
    want = list(rng.choice(["boss", "rib", "other"], size=int(rng.integers(3, 7)), p=[0.36, 0.34, 0.30]))
    if walls and rng.random() < 0.6:
        f = wall_boss(rng, walls, placed)
        if f is not None:
            placed.append(f)
    flat = [s for s in sites if s.curved_r is None]
    if flat and rng.random() < 0.25:
        placed += radial_ribs(rng, flat[int(rng.integers(len(flat)))], placed)
    for label in want:
        for _ in range(12):
            site = sites[int(rng.choice(len(sites), p=weights / weights.sum()))]
            try:
                f = make_feature(rng, label, min(site.room, 70.0), site.emb)
            except Exception:  # noqa: BLE001 - a failed OCCT construction: draw again
                continue
            if not ok(f.solid):
                continue
            got = site.pick(rng, f.reach, f.along)
            if got is None:
                continue
            theta = 0.0 if site.curved_r is not None else float(rng.uniform(0, 2 * math.pi))
            f.world = frame_loc(*got, theta) * f.solid
            if far_enough(f, placed):
                placed.append(f)
                break
    if len(placed) < 2:
        return None
    part = base
    for f in placed:
        part = part + f.world
    if not ok(part):
        return None
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    tr = gp_Trsf()
    tr.SetRotation(gp_Quaternion(*map(float, q)))
    mv = gp_Trsf()
    mv.SetTranslation(gp_Vec(*map(float, rng.uniform(-120, 120, 3))))
    motion = Location(mv.Multiplied(tr))
    part, base_w = motion * part, motion * base
    feats_w = [motion * f.world for f in placed]
    step = out / f"{name}.step"
    export_step(part, str(step))
    # a fixed time stamp in the header: same seed, byte-identical files
    txt = step.read_text()
    step.write_text(re.sub(r"FILE_NAME\('([^']*)','[^']*'", r"FILE_NAME('\1','2000-01-01T00:00:00'", txt, count=1))
    cp = load_part(step)
    BRepMesh_IncrementalMesh(cp.shape, 0.5, False, 0.5, True)
    lab = label_faces(cp.faces, base_w, feats_w)
    if -2 in lab:
        step.unlink()
        return None
    features, counts = [], {}
    for i, f in enumerate(placed):
        faces = [k + 1 for k, v in enumerate(lab) if v == i]
        if not faces:
            continue
        counts[f.label] = counts.get(f.label, 0) + 1
        features.append({"id": f"{f.label}-{counts[f.label]}", "faces": [f"Face{k}" for k in faces], "label": f.label,
                         "kind": f.kind, "dims_mm": {k: round(float(v), 1) for k, v in f.dims.items()}})
    if len(features) < 2:
        step.unlink()
        return None
    fmap = {"format": "ffc-features/1", "part": step.name, "units": "mm", "features": features,
            "holdout": {"template": kind, "generator": "benchmarks/holdout2/generate.py"}}
    (out / f"{name}.features.json").write_text(json.dumps(fmap, indent=1) + "\n")
    return kind, features


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="second independent hold-out generator")
    ap.add_argument("out_dir", type=Path)
    ap.add_argument("--count", type=int, default=40)
    ap.add_argument("--seed", type=int, default=2)
    a = ap.parse_args(argv)
    a.out_dir.mkdir(parents=True, exist_ok=True)
    made = attempts = 0
    while made < a.count and attempts < 4 * a.count:
        rng = np.random.default_rng([a.seed, attempts])
        attempts += 1
        name = f"h2s{a.seed:02d}_{made:03d}"
        t0 = time.time()
        try:
            res = make_part(rng, a.out_dir, name)
        except Exception as exc:  # noqa: BLE001 - a failed boolean: next attempt
            print(f"skip ({type(exc).__name__}: {exc})", file=sys.stderr)
            res = None
        if res is None:
            continue
        made += 1
        kind, feats = res
        print(f"{name} {kind:8s} {time.time() - t0:5.1f}s " + " ".join(f"{f['label']}:{f['kind']}" for f in feats), flush=True)
    print(f"{made} parts in {attempts} attempts -> {a.out_dir}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
