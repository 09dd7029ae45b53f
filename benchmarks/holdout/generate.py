#!/usr/bin/env python
"""Independent hold-out generator of labelled cast/forged/moulded parts (build123d).

    python benchmarks/holdout/generate.py OUT_DIR --count N --seed S [--render]

Writes OUT_DIR/PART.step + OUT_DIR/PART.features.json (ffc-features/1, labels boss/rib/other).
Written WITHOUT reading ffc_cad/synth: it is the "other hands" check of generalisation.

How the ground truth is made: every part = a base body B (plate, housing, angle bracket, lever arm)
plus feature solids F_i fused onto it. After fusing, blending the feet and drilling, the part is
rotated to a random pose, written to STEP and re-read with ffc_cad.cad.reader.load_part. Each face of
the re-read part is then classified geometrically: a face whose sample points lie on the boundary of
B is a base face; any other face belongs to the feature solid F_i nearest to it (walls, top, hole,
own fillets, blending fillet at the foot). Features are kept >= GAP mm apart, so this is unambiguous.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np
from build123d import (Align, Axis, Box, Circle, Cone, Cylinder, Location, Plane, Polygon, Pos,
                       Rectangle, RectangleRounded, SlotOverall, Sphere, export_step, extrude, fillet,
                       Compound)
from OCP.BRep import BRep_Builder
from OCP.gp import gp_Quaternion, gp_Trsf, gp_Vec
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
from OCP.TopExp import TopExp
from OCP.TopoDS import TopoDS, TopoDS_Compound

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from _geom import dist_point_shape, face_sample_points, mesh_shape, render  # noqa: E402
from ffc_cad.cad.reader import load_part  # noqa: E402

GAP = 3.0  # minimum clearance between two features' solids (before blending), mm


# ----------------------------------------------------------------------------- feature solids
class Feat:
    def __init__(self, solid, label, kind, blend=0.0, hole=None, params=None):
        self.solid = solid  # local frame: foot on z=0, grows +z, embedded below z=0
        self.label = label
        self.kind = kind
        self.blend = blend  # radius of the blending fillet at the foot (0: sharp)
        self.hole = hole  # (radius, z_top, depth) in the local frame
        self.params = params or {}
        self.placed = None
        self.hole_solid = None


def _valid(s):
    v = s.is_valid
    return v() if callable(v) else bool(v)


def _try_fillet(part, edges, r):
    if r <= 0 or not edges:
        return part
    try:
        out = fillet(edges, r)
        if _valid(out):
            return out
    except Exception:
        pass
    return part


def make_boss(rng, r=None, h=None, emb=0.5, hole_p=0.6):
    r = r if r is not None else float(rng.uniform(2.5, 18))
    h = h if h is not None else float(np.clip(r * rng.uniform(0.7, 3.5), 4, 45))
    draft = float(rng.choice([0, 0, 1, 2, 3]))
    rt = r - h * math.tan(math.radians(draft))
    s = Pos(0, 0, -emb) * Cone(r + emb * math.tan(math.radians(draft)), rt, h + emb,
                               align=(Align.CENTER, Align.CENTER, Align.MIN)) if draft else \
        Pos(0, 0, -emb) * Cylinder(r, h + emb, align=(Align.CENTER, Align.CENTER, Align.MIN))
    step = rng.random() < 0.15 and h > 8
    if step:  # stepped boss: a smaller spigot on top
        h2 = float(rng.uniform(0.2, 0.4) * h)
        s = s + Pos(0, 0, h - 0.01) * Cylinder(rt * rng.uniform(0.55, 0.75), h2,
                                               align=(Align.CENTER, Align.CENTER, Align.MIN))
        rt = rt * 0.55
        h = h + h2 - 0.01
    if rng.random() < 0.55:
        top = [e for e in s.edges() if abs(e.center().Z - h) < 1e-3]
        s = _try_fillet(s, top, float(min(rt, h) * rng.uniform(0.08, 0.3)))
    hole = None
    if rng.random() < hole_p:
        hr = float(rt * rng.uniform(0.3, 0.6))
        depth = float(h * rng.uniform(0.5, 1.0))
        hole = (hr, h, depth)
    blend = float(rng.choice([0, 0.5, 1.0, 1.5, 2.0]) if rng.random() < 0.75 else 0)
    blend = min(blend, 0.3 * r)
    fp = r + blend
    return Feat(s, "boss", "boss" + ("-step" if step else "") + ("-draft" if draft else ""), blend, hole,
                {"r": r, "h": h, "footprint": fp})


def make_rib(rng, L=None, w=None, h=None, emb=0.5, sloped_p=0.45):
    w = w if w is not None else float(rng.uniform(1.5, 6))
    h = h if h is not None else float(rng.uniform(max(4, 1.5 * w), max(6, min(30, 6 * w))))
    L = L if L is not None else float(rng.uniform(max(15, 3 * h), 110))
    draft = float(rng.choice([0, 0, 0.5, 1, 2]))
    if draft and h * math.tan(math.radians(draft)) > 0.25 * w:
        draft = math.degrees(math.atan(0.25 * w / h))
    base = Pos(0, 0, -emb) * Rectangle(L, w)
    s = extrude(base, amount=h + emb, taper=draft) if draft else extrude(base, amount=h + emb)
    kind = "rib"
    if rng.random() < sloped_p and L > 2.5 * h:  # ends run out in a slope (a typical casting rib)
        sl = float(rng.uniform(0.6, 1.5) * h)
        prof = Plane.XZ * Polygon((-L / 2 - 1, -emb - 1), (L / 2 + 1, -emb - 1), (L / 2 + 1, 0.6),
                                  (L / 2 - sl, h), (-L / 2 + sl, h), (-L / 2 - 1, 0.6), align=None)
        s = s & extrude(prof, amount=w * 2, both=True)
        kind += "-sloped"
    if rng.random() < 0.5:
        zt = max(v.Z for v in s.vertices())
        top = [f for f in s.faces() if abs(f.center().Z - zt) < 1e-3]
        if top:
            wt = w - 2 * h * math.tan(math.radians(draft))
            s2 = _try_fillet(s, top[0].edges(), float(wt * rng.uniform(0.25, 0.45)))
            if s2 is not s:
                kind += "-round"
            s = s2
    blend = float(min(rng.choice([0, 0.5, 1.0, 1.5]), 0.5 * w)) if rng.random() < 0.75 else 0.0
    return Feat(s, "rib", kind + ("-draft" if draft else ""), blend, None,
                {"L": L, "w": w, "h": h, "footprint": None, "half": (L / 2 + blend, w / 2 + blend)})


def make_gusset(rng, a, b, w, emb=0.5):
    """Triangular rib in the corner between a floor (z=0, x>0) and a wall (x=0, z>0)."""
    c1 = float(rng.uniform(0, 0.15) * b)
    c2 = float(rng.uniform(0, 0.15) * a)
    prof = Plane.XZ * Polygon((-emb, -emb), (a, -emb), (a, c1), (c2, b), (-emb, b), align=None)
    s = extrude(prof, amount=w / 2, both=True)
    kind = "gusset"
    if rng.random() < 0.4:
        # round the free edges of the sloped face
        fs = [f for f in s.faces() if abs(f.normal_at().Y) < 0.1 and f.normal_at().X > 0.2 and f.normal_at().Z > 0.2]
        if fs:
            s2 = _try_fillet(s, fs[0].edges().filter_by(Axis.Y, reverse=True), float(w * 0.4))
            if s2 is not s:
                kind += "-round"
            s = s2
    blend = float(min(rng.choice([0, 0.5, 1.0]), 0.4 * w))
    return Feat(s, "rib", kind, blend, None, {"a": a, "b": b, "w": w})


def make_pad(rng, emb=0.5):
    kind = rng.choice(["pad-rect", "pad-obround", "pad-taper"])
    lx = float(rng.uniform(8, 50))
    ly = float(rng.uniform(0.4, 1.0) * lx)
    h = float(rng.uniform(1.0, 6.0))
    if kind == "pad-obround":
        ly = min(ly, lx * 0.7)
        sk = Pos(0, 0, -emb) * SlotOverall(lx, ly)
        s = extrude(sk, amount=h + emb)
    elif kind == "pad-taper":
        sk = Pos(0, 0, -emb) * RectangleRounded(lx, ly, float(min(lx, ly) * rng.uniform(0.05, 0.3)))
        s = extrude(sk, amount=h + emb, taper=float(rng.uniform(8, 30)))
    else:
        sk = Pos(0, 0, -emb) * RectangleRounded(lx, ly, float(min(lx, ly) * rng.uniform(0.05, 0.45)))
        s = extrude(sk, amount=h + emb)
    if rng.random() < 0.4 and kind != "pad-taper":
        zt = max(v.Z for v in s.vertices())
        top = [f for f in s.faces() if abs(f.center().Z - zt) < 1e-3]
        if top:
            s = _try_fillet(s, top[0].edges(), float(h * rng.uniform(0.2, 0.5)))
    blend = float(min(rng.choice([0, 0.5, 1.0]), 0.3 * h))
    return Feat(s, "other", kind, blend, None, {"half": (lx / 2 + blend, ly / 2 + blend), "lx": lx, "ly": ly, "h": h})


def make_bump(rng, emb=0.5):
    R = float(rng.uniform(4, 30))
    h = float(rng.uniform(0.25, 0.7) * R)
    s = (Pos(0, 0, h - R) * Sphere(R)) & Pos(0, 0, -emb) * Box(4 * R, 4 * R, 2 * R, align=(Align.CENTER, Align.CENTER, Align.MIN))
    rb = math.sqrt(R * R - (R - h) ** 2)
    return Feat(s, "other", "bump", float(min(rng.choice([0, 0.5, 1.0]), 0.2 * rb)), None,
                {"footprint": rb + 1, "R": R, "h": h, "r": rb})


_LETTERS = {  # strokes on a 3 x 5 grid: (x0, y0, x1, y1)
    "L": [(0, 0, 1, 5), (0, 0, 3, 1)],
    "T": [(1, 0, 2, 5), (0, 4, 3, 5)],
    "E": [(0, 0, 1, 5), (0, 0, 3, 1), (0, 2, 2.5, 3), (0, 4, 3, 5)],
    "F": [(0, 0, 1, 5), (0, 2, 2.5, 3), (0, 4, 3, 5)],
    "H": [(0, 0, 1, 5), (2, 0, 3, 5), (0, 2, 3, 3)],
    "U": [(0, 0, 1, 5), (2, 0, 3, 5), (0, 0, 3, 1)],
    "C": [(0, 0, 1, 5), (0, 0, 3, 1), (0, 4, 3, 5)],
}


def make_letter(rng, emb=0.3):
    ch = str(rng.choice(list(_LETTERS)))
    sw = float(rng.uniform(1.5, 4.0))  # stroke width
    h = float(rng.uniform(0.6, 2.5))
    s = None
    for x0, y0, x1, y1 in _LETTERS[ch]:
        b = Pos((x0 + x1) / 2 * sw - 1.5 * sw, (y0 + y1) / 2 * sw - 2.5 * sw, -emb) * Box(
            (x1 - x0) * sw, (y1 - y0) * sw, h + emb, align=(Align.CENTER, Align.CENTER, Align.MIN))
        s = b if s is None else s + b
    s = s.clean()
    return Feat(s, "other", "letter-" + ch, 0.0, None, {"half": (1.5 * sw, 2.5 * sw), "w": sw, "h": h, "lx": 3 * sw, "ly": 5 * sw})


def make_local_other(rng):
    u = rng.random()
    return make_pad(rng) if u < 0.5 else make_bump(rng) if u < 0.75 else make_letter(rng)


# ----------------------------------------------------------------------------- placement
def footprint_half(f: Feat):
    p = f.params
    if p.get("half"):
        return p["half"]
    r = p.get("footprint", 5)
    return (r, r)


def place_on_site(rng, f: Feat, site, placed, tries=40):
    """site = (Plane, (umin, umax, vmin, vmax)). Returns True when f fits without clashing."""
    plane, (u0, u1, v0, v1) = site
    hx, hy = footprint_half(f)
    for _ in range(tries):
        yaw = float(rng.choice([0, 90])) if rng.random() < 0.6 else float(rng.uniform(0, 180))
        c, s = abs(math.cos(math.radians(yaw))), abs(math.sin(math.radians(yaw)))
        ex, ey = hx * c + hy * s, hx * s + hy * c
        if u1 - u0 < 2 * ex or v1 - v0 < 2 * ey:
            continue
        u = float(rng.uniform(u0 + ex, u1 - ex))
        v = float(rng.uniform(v0 + ey, v1 - ey))
        loc = Location(plane) * Pos(u, v, 0) * Location((0, 0, 0), (0, 0, 1), yaw)
        cand = loc * f.solid
        if all(cand.distance_to(g.placed) >= GAP + f.blend + g.blend for g in placed):
            f.placed = cand
            f.loc = loc
            return True
    return False


def fix(f: Feat, loc, placed):
    cand = loc * f.solid
    if all(cand.distance_to(g.placed) >= GAP + f.blend + g.blend for g in placed):
        f.placed = cand
        f.loc = loc
        return True
    return False


# ----------------------------------------------------------------------------- part templates
def tmpl_plate(rng):
    L = float(rng.uniform(50, 220))
    W = float(rng.uniform(0.4, 1.0) * L)
    t = float(rng.uniform(3, 12))
    B = Box(L, W, t, align=(Align.CENTER, Align.CENTER, Align.MIN))
    if rng.random() < 0.6:
        B = _try_fillet(B, B.edges().filter_by(Axis.Z), float(rng.uniform(2, min(L, W) * 0.2)))
    if rng.random() < 0.4:
        top = B.faces().sort_by(Axis.Z)[-1]
        B = _try_fillet(B, top.edges(), float(min(t * 0.4, 3)))
    m = 4.0
    top = (Plane.XY.offset(t), (-L / 2 + m, L / 2 - m, -W / 2 + m, W / 2 - m))
    bot = (Plane(origin=(0, 0, 0), x_dir=(1, 0, 0), z_dir=(0, 0, -1)), (-L / 2 + m, L / 2 - m, -W / 2 + m, W / 2 - m))
    feats = []
    wish = []
    n = int(rng.integers(2, 5))
    for _ in range(n):
        u = rng.random()
        side = top if rng.random() < 0.7 else bot
        if u < 0.33:
            f = make_boss(rng, emb=min(0.5, t / 3))
        elif u < 0.62:
            f = make_rib(rng, emb=min(0.5, t / 3))
            f.params["half"] = (min(f.params["half"][0], L / 2 - m - 1), f.params["half"][1])
            if f.params["L"] > L - 2 * m - 2:
                f = make_rib(rng, L=float(rng.uniform(15, max(16, L - 2 * m - 4))), emb=min(0.5, t / 3))
        else:
            f = make_local_other(rng)
        wish.append((f, side))
    for f, side in wish:
        if place_on_site(rng, f, side, feats):
            feats.append(f)
    return "plate", B, feats


def tmpl_housing(rng):
    L = float(rng.uniform(60, 200))
    W = float(rng.uniform(0.5, 1.0) * L)
    H = float(rng.uniform(20, 70))
    t = float(rng.uniform(2, 6))
    tf = float(rng.uniform(3, 8))
    ro = float(rng.uniform(t + 1, min(L, W) * 0.15 + t + 1))
    outer = Box(L, W, H, align=(Align.CENTER, Align.CENTER, Align.MIN))
    outer = _try_fillet(outer, outer.edges().filter_by(Axis.Z), ro)
    inner = Pos(0, 0, tf) * Box(L - 2 * t, W - 2 * t, H, align=(Align.CENTER, Align.CENTER, Align.MIN))
    inner = _try_fillet(inner, inner.edges().filter_by(Axis.Z), ro - t)
    B = outer - inner
    feats = []
    iL, iW = L / 2 - t, W / 2 - t
    m = ro + 3
    floor = (Plane.XY.offset(tf), (-iL + m, iL - m, -iW + m, iW - m))
    hmax = H - tf - 1.5
    # webs wall to wall (ribs) first, at fixed places
    if rng.random() < 0.6:
        w = float(rng.uniform(1.5, min(5, t * 1.5)))
        h = float(rng.uniform(0.3, 0.95) * hmax)
        along_x = rng.random() < 0.5
        span = 2 * (iW if along_x else iL) + t  # into both walls by t/2
        f = make_rib(rng, L=span, w=w, h=h, sloped_p=0.0)
        pos = float(rng.uniform(-0.6, 0.6) * ((iL if along_x else iW) - m))
        loc = Location(Plane.XY.offset(tf)) * (Pos(pos, 0, 0) * Location((0, 0, 0), (0, 0, 1), 90) if along_x else Pos(0, pos, 0))
        f.kind = "web" + f.kind[3:]
        fix(f, loc, feats) and feats.append(f)
    # gussets against the inner walls
    for _ in range(int(rng.integers(0, 2))):
        b = float(rng.uniform(0.4, 0.95) * hmax)
        a = float(rng.uniform(0.3, 0.9) * b)
        w = float(rng.uniform(1.5, 4))
        f = make_gusset(rng, a, b, w)
        wall = int(rng.integers(0, 4))
        # local gusset: wall at x=0, floor at z=0, x>0 into the cavity
        if wall in (0, 1):  # walls x = -iL / +iL
            y = float(rng.uniform(-iW + m, iW - m))
            x = -iL if wall == 0 else iL
            loc = Location(Plane.XY.offset(tf)) * Pos(x, y, 0) * Location((0, 0, 0), (0, 0, 1), 0 if wall == 0 else 180)
        else:
            xx = float(rng.uniform(-iL + m, iL - m))
            y = -iW if wall == 2 else iW
            loc = Location(Plane.XY.offset(tf)) * Pos(xx, y, 0) * Location((0, 0, 0), (0, 0, 1), 90 if wall == 2 else -90)
        fix(f, loc, feats) and feats.append(f)
    # screw bosses on the floor
    for _ in range(int(rng.integers(1, 4))):
        r = float(rng.uniform(2.5, 9))
        f = make_boss(rng, r=r, h=float(rng.uniform(max(4, 0.5 * r), max(5, hmax))), hole_p=0.8)
        place_on_site(rng, f, floor, feats) and feats.append(f)
    # outside: feet/pads/bumps/letters on the bottom
    bot = (Plane(origin=(0, 0, 0), x_dir=(1, 0, 0), z_dir=(0, 0, -1)), (-L / 2 + ro + 3, L / 2 - ro - 3, -W / 2 + ro + 3, W / 2 - ro - 3))
    for _ in range(int(rng.integers(1, 3))):
        f = make_local_other(rng) if rng.random() < 0.85 else make_rib(rng, emb=0.5)
        place_on_site(rng, f, bot, feats) and feats.append(f)
    return "housing", B, feats


def tmpl_bracket(rng):
    L = float(rng.uniform(50, 160))
    W = float(rng.uniform(30, 120))
    t = float(rng.uniform(4, 12))
    H = float(rng.uniform(30, 120))
    B = Box(L, W, t, align=(Align.MIN, Align.CENTER, Align.MIN)) + Box(t, W, H, align=(Align.MIN, Align.CENTER, Align.MIN))
    B = B.clean()
    feats = []
    # gussets in the inside corner (x=t, z=t)
    ng = 1 if rng.random() < 0.7 else 2
    ys = np.linspace(-W / 2, W / 2, ng + 2)[1:-1] if ng > 1 else [float(rng.uniform(-0.2, 0.2) * W)]
    for y in ys:
        b = float(rng.uniform(0.35, 0.8) * (H - t))
        a = float(rng.uniform(0.35, 0.8) * (L - t))
        f = make_gusset(rng, a, b, float(rng.uniform(2, 8)))
        fix(f, Location(Plane.XY.offset(t)) * Pos(t, float(y), 0), feats) and feats.append(f)
    floor = (Plane.XY.offset(t), (t + 3, L - 3, -W / 2 + 3, W / 2 - 3))
    back = (Plane(origin=(0, 0, 0), x_dir=(0, 1, 0), z_dir=(-1, 0, 0)), (-W / 2 + 3, W / 2 - 3, t + 3, H - 3))
    under = (Plane(origin=(0, 0, 0), x_dir=(1, 0, 0), z_dir=(0, 0, -1)), (t + 3, L - 3, -W / 2 + 3, W / 2 - 3))
    for _ in range(int(rng.integers(1, 4))):
        u = rng.random()
        site = [floor, back, under][int(rng.integers(0, 3))]
        f = make_boss(rng, r=float(rng.uniform(3, 14))) if u < 0.4 else make_local_other(rng) if u < 0.85 else make_rib(rng, L=float(rng.uniform(15, 50)))
        place_on_site(rng, f, site, feats) and feats.append(f)
    return "bracket", B, feats


def _arm_profile(d, r1, r2):
    a = math.acos((r1 - r2) / d)
    ca, sa = math.cos(a), math.sin(a)
    poly = Polygon((r1 * ca, r1 * sa), (d + r2 * ca, r2 * sa), (d + r2 * ca, -r2 * sa), (r1 * ca, -r1 * sa), align=None)
    return poly + Circle(r1) + Pos(d, 0) * Circle(r2)


def tmpl_lever(rng):
    d = float(rng.uniform(40, 150))
    r1 = float(rng.uniform(5, 18))
    r2 = float(rng.uniform(0.5, 1.0) * r1)
    t = float(rng.uniform(3, 10))
    B = extrude(_arm_profile(d, r1, r2), amount=t)
    feats = []
    for cx, r in ((0.0, r1), (d, r2)):
        if rng.random() < 0.85:
            R = float(r * rng.uniform(1.15, 1.5))
            up = float(rng.uniform(0.3, 1.5) * t + 1.5)
            dn = float(rng.uniform(0.0, 1.0) * t + 1.5)
            s = Pos(0, 0, -dn) * Cylinder(R, t + up + dn, align=(Align.CENTER, Align.CENTER, Align.MIN))
            if rng.random() < 0.5:
                s = _try_fillet(s, s.edges().filter_by(lambda e: e.geom_type.name == "CIRCLE"), float(min(R * 0.15, 1.5)))
            hole = (float(R * rng.uniform(0.35, 0.6)), t + up + 1, t + up + dn + 2) if rng.random() < 0.8 else None
            f = Feat(s, "boss", "hub", float(rng.choice([0, 0.5, 1.0])), hole, {"r": R, "h": t + up + dn})
            fix(f, Pos(cx, 0, 0), feats) and feats.append(f)
    if rng.random() < 0.7:
        R1 = r1 * 1.5 + GAP + 2
        R2 = r2 * 1.5 + GAP + 2
        Lr = d - R1 - R2
        if Lr > 12:
            w = float(rng.uniform(1.5, min(5, r2)))
            f = make_rib(rng, L=Lr, w=w, h=float(rng.uniform(2, 8)))
            fix(f, Pos(R1 + Lr / 2, 0, t), feats) and feats.append(f)
    if rng.random() < 0.3:
        f = make_letter(rng)
        if f.params["half"][0] * 2 < r2 * 1.6:
            place_on_site(rng, f, (Plane(origin=(0, 0, 0), x_dir=(1, 0, 0), z_dir=(0, 0, -1)),
                                   (r1 * 1.5 + 3, d - r2 * 1.5 - 3, -r2 * 0.8, r2 * 0.8)), feats) and feats.append(f)
    return "lever", B, feats


TEMPLATES = [(tmpl_plate, 0.33), (tmpl_housing, 0.27), (tmpl_bracket, 0.2), (tmpl_lever, 0.2)]


# ----------------------------------------------------------------------------- labelling
def _compound(shapes):
    comp = TopoDS_Compound()
    bb = BRep_Builder()
    bb.MakeCompound(comp)
    for s in shapes:
        bb.Add(comp, s)
    return comp


def classify_faces(faces, base_solid, feat_solids, tol=2e-3):
    """For each face: -1 (base) or index of the feature it belongs to."""
    bshell = _compound([f.wrapped for f in base_solid.faces()])
    out = []
    for fc in faces:
        pts = face_sample_points(fc, 3)
        db = [dist_point_shape(p, bshell) for p in pts]
        if pts and np.median(db) < tol:
            out.append(-1)
            continue
        ds = [np.mean([dist_point_shape(p, fs) for p in pts]) for fs in feat_solids]
        out.append(int(np.argmin(ds)) if ds and min(ds) < 60 else -2)
    return out


def blend_feet(part, B, feats):
    """Fillet the edges between base faces and feature i's faces (radius feats[i].blend)."""
    for i, f in enumerate(feats):
        if f.blend <= 0:
            continue
        faces = part.faces()
        mesh_shape(part.wrapped, 0.5, 0.5)
        lab = classify_faces([x.wrapped for x in faces], B, [g.placed.wrapped for g in feats])
        base_edges = [e for k, x in enumerate(faces) if lab[k] == -1 for e in x.edges()]
        feat_edges = [e for k, x in enumerate(faces) if lab[k] == i for e in x.edges()]
        edges = []
        for e in feat_edges:
            if any(e.wrapped.IsSame(b.wrapped) for b in base_edges) and not any(e.wrapped.IsSame(x.wrapped) for x in edges):
                edges.append(e)
        if edges:
            new = _try_fillet(part, edges, f.blend)
            if new is not part:
                part = new
                f.kind += "-blend"
    return part


def random_rotation(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    t = gp_Trsf()
    t.SetRotation(gp_Quaternion(*[float(x) for x in q]))
    t2 = gp_Trsf()
    t2.SetTranslation(gp_Vec(*[float(x) for x in rng.uniform(-100, 100, 3)]))
    return Location(t2.Multiplied(t))


def make_part(rng, out_dir: Path, name: str, do_render: bool):
    u = rng.random()
    acc = 0
    for fn, p in TEMPLATES:
        acc += p
        if u < acc:
            break
    kind, B, feats = fn(rng)
    if len(feats) < 2:
        return None
    part = B
    for f in feats:
        part = part + f.placed
    part = blend_feet(part, B, feats)
    for f in feats:
        if f.hole:
            hr, zt, depth = f.hole
            hs = f.loc * (Pos(0, 0, zt - depth) * Cylinder(hr, depth + 5, align=(Align.CENTER, Align.CENTER, Align.MIN)))
            part = part - hs
    if not _valid(part) or len(part.solids()) != 1:
        return None
    rot = random_rotation(rng)
    part = rot * part
    Bw = rot * B
    fsol = [(rot * f.placed).wrapped for f in feats]
    step = out_dir / f"{name}.step"
    export_step(part, str(step))
    cp = load_part(step)
    mesh_shape(cp.shape, 0.5, 0.5)
    lab = classify_faces(cp.faces, Bw, fsol)
    if -2 in lab:
        step.unlink()
        return None
    features = []
    counts = {}
    for i, f in enumerate(feats):
        fn_ = [k + 1 for k, l in enumerate(lab) if l == i]
        if not fn_:
            continue
        counts[f.label] = counts.get(f.label, 0) + 1
        dims = {k: round(float(v), 1) for k, v in f.params.items() if k in ("r", "h", "L", "w", "a", "b", "R", "lx", "ly")}
        if f.hole:
            dims["hole_r"] = round(f.hole[0], 1)
        if f.blend:
            dims["blend"] = f.blend
        features.append({"id": f"{f.label}-{counts[f.label]}", "faces": [f"Face{k}" for k in fn_], "label": f.label,
                         "kind": f.kind, "dims_mm": dims})
    if len(features) < 2:
        step.unlink()
        return None
    fmap = {"format": "ffc-features/1", "part": step.name, "units": "mm", "features": features,
            "holdout": {"template": kind, "generator": "benchmarks/holdout/generate.py"}}
    (out_dir / f"{name}.features.json").write_text(json.dumps(fmap, indent=1))
    if do_render:
        labels = {}
        for ft in features:
            for fnm in ft["faces"]:
                labels[int(fnm[4:])] = ft["label"]
        render(cp.faces, labels, out_dir / f"{name}.png", f"{name} ({kind}): " + ", ".join(
            f"{ft['id']}={ft['kind']}" for ft in features))
    return kind, features


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    ap.add_argument("out_dir", type=Path)
    ap.add_argument("--count", type=int, default=30)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--render", action="store_true", help="also write PART.png (faces coloured by label)")
    a = ap.parse_args(argv)
    a.out_dir.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(a.seed)
    made, attempts = 0, 0
    while made < a.count and attempts < a.count * 4:
        attempts += 1
        name = f"ho{a.seed:02d}_{made:03d}"
        t0 = time.time()
        try:
            res = make_part(rng, a.out_dir, name, a.render)
        except Exception as exc:  # a failed boolean/fillet: skip this part
            print(f"skip ({type(exc).__name__}: {exc})", file=sys.stderr)
            if os.environ.get("HO_DEBUG"):
                import traceback; traceback.print_exc()
            res = None
        if res is None:
            continue
        made += 1
        kind, features = res
        print(f"{name}  {kind:8s} {time.time() - t0:5.1f}s  " + " ".join(f"{f['label']}:{f['kind']}({len(f['faces'])})" for f in features),
              flush=True)
    print(f"{made} parts in {attempts} attempts -> {a.out_dir}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
