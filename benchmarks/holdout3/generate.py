#!/usr/bin/env python
"""Third independent hold-out generator of labelled cast parts (issue 11).

Written from casting practice without reading the training generator or the other hold-out generators.
Bases: cast valve bodies (flanged hollow cylinder), ramp blocks (a 20-45 deg inclined face), conical
covers (frustum on a flange) and domed covers (flange plate with a spherical cap). Features stand with
their axis normal to the (flat, inclined, cylindrical, conical or spherical) surface they sit on.

Ground truth is geometric: every feature solid (with its own holes, chamfers and rounds) and the base
are placed, fused, given foot fillets, moved by a random rigid motion, written to STEP and re-read with
``ffc_cad.cad.reader.load_part``. A face of the re-read part is a base face when it lies on the
(moved) base solid's boundary within 0.05 mm, else it belongs to the feature on whose solid's boundary
it lies; a face on no boundary (a foot fillet made after fusion) goes to the one feature it touches.

    python benchmarks/holdout3/generate.py OUT --count 40 --seed 3
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from build123d import (Align, Axis, Box, Cone, Cylinder, Part, Plane, Polygon, Pos,
                       RectangleRounded, RegularPolygon, Rot, SlotOverall, Sphere, chamfer, extrude,
                       fillet)
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepAlgoAPI import BRepAlgoAPI_Fuse
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex, BRepBuilderAPI_Transform
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepExtrema import BRepExtrema_DistShapeShape
from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet
from OCP.BRepMesh import BRepMesh_IncrementalMesh
from OCP.IFSelect import IFSelect_RetDone
from OCP.Interface import Interface_Static
from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
from OCP.STEPControl import STEPControl_AsIs, STEPControl_Controller, STEPControl_Writer
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_SOLID
from OCP.TopExp import TopExp, TopExp_Explorer
from OCP.TopLoc import TopLoc_Location
from OCP.TopoDS import TopoDS_Compound, TopoDS_Shape
from OCP.gp import gp_Ax1, gp_Dir, gp_Pnt, gp_Trsf, gp_Vec

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from ffc_cad.cad.occt import (IndexedDataMapOfShapeListOfShape, IndexedMapOfShape, ListOfShape,  # noqa: E402
                             as_edge, as_face)
from ffc_cad.cad._quiet import quiet_stdout  # noqa: E402
from ffc_cad.cad.reader import load_part  # noqa: E402

TOL = 0.05          # mm: a face lies on a solid's boundary when all its sample points are this close
GAP = 7.0           # mm: least distance between two feature solids (foot fillets <= 2.5 mm each)
EMBED_EXTRA = 2.0   # mm: how far a feature solid reaches below the surface beyond the sag


# ----------------------------------------------------------------------------------------------
# features, built in a local frame: z = surface normal, foot at z = 0 reaching down to z = -e,
# x = the direction along which the surface is straight (ribs run along x)
# ----------------------------------------------------------------------------------------------
@dataclass
class Feat:
    label: str
    kind: str
    solid: Part
    ax: float            # half extent along local x
    ay: float            # half extent along local y
    dims: dict
    min_faces: int
    placed: TopoDS_Shape | None = None
    # largest sag of the surface under the footprint: a flat-topped frame on a pipe would grow rib-tall
    # bars at its sides, so low "other" features only go where the surface is (nearly) flat
    max_sag: float = math.inf


def _u(rng, lo, hi):
    return float(rng.uniform(lo, hi))


def _r(x):
    return round(float(x), 2)


def boss_chamfered(rng, e):
    d = _u(rng, 16, 36)
    h = _u(rng, 0.6, 1.2) * d
    draft = _u(rng, 3, 7)
    rt = d / 2
    rb = rt + (h + e) * math.tan(math.radians(draft))
    s = Pos(0, 0, -e) * Cone(rb, rt, h + e, align=(Align.CENTER, Align.CENTER, Align.MIN))
    c = _u(rng, 0.12, 0.2) * d
    s = chamfer(s.edges().group_by(Axis.Z)[-1], c)
    dims = {"diameter": _r(d), "height": _r(h), "draft_deg": _r(draft), "chamfer": _r(c)}
    if rng.random() < 0.6:
        bd = _u(rng, 0.3, 0.42) * d
        depth = _u(rng, 0.4, 0.7) * h
        s = s - Pos(0, 0, h - depth) * Cylinder(bd / 2, depth + 1, align=(Align.CENTER, Align.CENTER, Align.MIN))
        dims.update(bore=_r(bd), bore_depth=_r(depth))
    return Feat("boss", "boss_chamfered_drafted", s, rb, rb, dims, 3)


def boss_stepped(rng, e):
    d1 = _u(rng, 24, 44)
    d2 = _u(rng, 0.55, 0.72) * d1
    h1 = _u(rng, 0.3, 0.5) * d1
    h2 = _u(rng, 0.4, 0.7) * d1
    s = Pos(0, 0, -e) * Cylinder(d1 / 2, h1 + e, align=(Align.CENTER, Align.CENTER, Align.MIN))
    s = s + Pos(0, 0, h1 - 0.5) * Cylinder(d2 / 2, h2 + 0.5, align=(Align.CENTER, Align.CENTER, Align.MIN))
    bd = _u(rng, 0.35, 0.5) * d2
    depth = h2 + _u(rng, 0.2, 0.6) * h1
    s = s - Pos(0, 0, h1 + h2 - depth) * Cylinder(bd / 2, depth + 1, align=(Align.CENTER, Align.CENTER, Align.MIN))
    dims = {"diameter": _r(d1), "upper_diameter": _r(d2), "height": _r(h1 + h2), "step_height": _r(h1),
            "bore": _r(bd), "bore_depth": _r(depth)}
    return Feat("boss", "boss_stepped_double_diameter", s, d1 / 2, d1 / 2, dims, 5)


def boss_hex_socket(rng, e):
    d = _u(rng, 18, 36)
    h = _u(rng, 0.6, 1.1) * d
    s = Pos(0, 0, -e) * Cylinder(d / 2, h + e, align=(Align.CENTER, Align.CENTER, Align.MIN))
    c = _u(rng, 0.8, 2.0)
    s = chamfer(s.edges().group_by(Axis.Z)[-1], c)
    af = _u(rng, 0.35, 0.5) * d            # across flats
    depth = _u(rng, 0.3, 0.5) * h
    hexa = extrude(Pos(0, 0, h - depth) * RegularPolygon(af / math.sqrt(3), 6), depth + 1)
    s = s - Rot(0, 0, _u(rng, 0, 60)) * hexa
    dims = {"diameter": _r(d), "height": _r(h), "socket_across_flats": _r(af), "socket_depth": _r(depth)}
    return Feat("boss", "boss_hex_socket", s, d / 2, d / 2, dims, 9)


def boss_cross_drilled(rng, e):
    d = _u(rng, 20, 36)
    h = _u(rng, 0.85, 1.3) * d
    s = Pos(0, 0, -e) * Cylinder(d / 2, h + e, align=(Align.CENTER, Align.CENTER, Align.MIN))
    hd = _u(rng, 0.28, 0.38) * d
    hz = _u(rng, 0.5, 0.65) * h
    s = s - Pos(0, 0, hz) * Rot(0, 90, 0) * Cylinder(hd / 2, 3 * d)
    dims = {"diameter": _r(d), "height": _r(h), "cross_hole": _r(hd), "cross_hole_height": _r(hz)}
    if rng.random() < 0.5:
        bd = _u(rng, 0.25, 0.32) * d
        depth = h - hz
        s = s - Pos(0, 0, h - depth) * Cylinder(bd / 2, depth + 1, align=(Align.CENTER, Align.CENTER, Align.MIN))
        dims["bore"] = _r(bd)
    return Feat("boss", "boss_cross_drilled", s, d / 2, d / 2, dims, 3)


def rib_peaked(rng, e):
    t = _u(rng, 4, 8)
    h = _u(rng, 12, 28)
    p = _u(rng, 0.5, 1.0) * t
    L = _u(rng, 40, 95)
    prof = Plane.YZ * Polygon((-t / 2, -e), (t / 2, -e), (t / 2, h), (0, h + p), (-t / 2, h), align=None)
    s = extrude(prof, L / 2, both=True)
    dims = {"length": _r(L), "thickness": _r(t), "height": _r(h + p), "shoulder_height": _r(h)}
    return Feat("rib", "rib_peaked_ridge", s, L / 2, t / 2, dims, 4)


def rib_sloping(rng, e):
    t = _u(rng, 3, 6)
    L = _u(rng, 50, 110)
    hhi = _u(rng, 20, 40)
    hlo = _u(rng, 2.2, 3.5) * t
    prof = Plane.XZ * Polygon((-L / 2, -e), (L / 2, -e), (L / 2, hlo), (-L / 2, hhi), align=None)
    s = extrude(prof, t / 2, both=True)
    if rng.random() < 0.5:
        s = Rot(0, 0, 180) * s
    dims = {"length": _r(L), "thickness": _r(t), "height": _r(hhi), "low_end_height": _r(hlo)}
    return Feat("rib", "rib_sloping_top", s, L / 2, t / 2, dims, 4)


def rib_rounded(rng, e):
    t = _u(rng, 5, 9)
    h = _u(rng, 14, 32)
    L = _u(rng, 40, 90)
    s = extrude(Pos(0, 0, -e) * SlotOverall(L, t), h + e)
    s = fillet(s.edges().group_by(Axis.Z)[-1], 0.42 * t)
    dims = {"length": _r(L), "thickness": _r(t), "height": _r(h), "top_round": _r(0.42 * t)}
    return Feat("rib", "rib_rounded_ends_round_top", s, L / 2, t / 2, dims, 4)


def other_drafted_pad(rng, e):
    w = _u(rng, 30, 60)
    ln = _u(rng, 25, 50)
    h = _u(rng, 2.5, 5)
    taper = _u(rng, 5, 10)
    rc = _u(rng, 3, 8)
    grow = (e) * math.tan(math.radians(taper))
    s = extrude(Pos(0, 0, -e) * RectangleRounded(w + 2 * grow, ln + 2 * grow, rc + grow), h + e, taper=taper)
    dims = {"width": _r(w), "length": _r(ln), "height": _r(h), "draft_deg": _r(taper), "corner_radius": _r(rc)}
    return Feat("other", "other_drafted_rect_pad", s, w / 2 + grow, ln / 2 + grow, dims, 3, max_sag=8.0)


def other_frame(rng, e):
    w = _u(rng, 45, 80)
    ln = _u(rng, 28, 50)
    b = _u(rng, 4, 7)
    h = _u(rng, 1.5, 3.5)
    rc = _u(rng, 2, 5)
    outer = extrude(Pos(0, 0, -e) * RectangleRounded(w, ln, rc + b), h + e)
    inner = extrude(Pos(0, 0, -e - 1) * RectangleRounded(w - 2 * b, ln - 2 * b, rc), h + e + 2)
    s = outer - inner
    dims = {"width": _r(w), "length": _r(ln), "bar_width": _r(b), "height": _r(h)}
    return Feat("other", "other_nameplate_frame", s, w / 2, ln / 2, dims, 6, max_sag=0.6)


def other_arrow(rng, e):
    sl = _u(rng, 30, 55)
    sw = _u(rng, 5, 8)
    hw = _u(rng, 14, 22)
    hl = _u(rng, 10, 16)
    h = _u(rng, 1.5, 3)
    x0 = -(sl + hl) / 2
    pts = [(x0, -sw / 2), (x0 + sl, -sw / 2), (x0 + sl, -hw / 2), (x0 + sl + hl, 0), (x0 + sl, hw / 2),
           (x0 + sl, sw / 2), (x0, sw / 2)]
    s = extrude(Pos(0, 0, -e) * Polygon(*pts, align=None), h + e)
    dims = {"length": _r(sl + hl), "shaft_width": _r(sw), "head_width": _r(hw), "height": _r(h)}
    return Feat("other", "other_flow_arrow", s, (sl + hl) / 2, hw / 2, dims, 7, max_sag=1.5)


def other_saddle(rng, e):
    w = _u(rng, 32, 50)      # across the groove
    ln = _u(rng, 26, 45)     # along the groove
    h = _u(rng, 14, 24)
    gd = _u(rng, 0.3, 0.45) * h
    gw = 2 * gd * math.tan(math.radians(_u(rng, 40, 50)))
    prof = Plane.YZ * Polygon((-w / 2, -e), (w / 2, -e), (w / 2, h), (gw / 2, h), (0, h - gd), (-gw / 2, h),
                              (-w / 2, h), align=None)
    s = extrude(prof, ln / 2, both=True)
    dims = {"width": _r(w), "length": _r(ln), "height": _r(h), "groove_depth": _r(gd)}
    return Feat("other", "other_v_saddle_block", s, ln / 2, w / 2, dims, 6)


BUILDERS = {
    "boss": [boss_chamfered, boss_stepped, boss_hex_socket, boss_cross_drilled],
    "rib": [rib_peaked, rib_sloping, rib_rounded],
    "other": [other_drafted_pad, other_frame, other_arrow, other_saddle],
}
# worst-case half extent per builder, to size the embedding before the feature is drawn
MAX_HALF = {"boss": 26.0, "rib": 5.0, "other": 40.0}


# ----------------------------------------------------------------------------------------------
# bases: each gives its solid and samples sites (origin, normal, straight direction, curvature radius)
# ----------------------------------------------------------------------------------------------
@dataclass
class Site:
    origin: np.ndarray
    z: np.ndarray
    x: np.ndarray
    rc: float            # smallest radius of curvature of the surface there (inf: flat)
    free_yaw: bool       # the feature may turn about z (flat or spherical surface)
    where: str


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


class Base:
    name = ""
    solid: Part
    dims: dict

    def site(self, rng, ax, ay) -> Site | None:  # pragma: no cover - interface
        raise NotImplementedError


class ValveBody(Base):
    """Cast valve/pump body: hollow cylinder along x with bolted end flanges."""
    name = "valve_body"

    def __init__(self, rng):
        self.R = _u(rng, 48, 75)
        self.wall = _u(rng, 17, 22)
        self.L = _u(rng, 150, 240)
        fr = self.R + _u(rng, 16, 28)
        ft = _u(rng, 12, 18)
        body = Rot(0, 90, 0) * Cylinder(self.R, self.L)
        for sx in (-1, 1):
            fl = Pos(sx * (self.L / 2 - ft / 2), 0, 0) * Rot(0, 90, 0) * Cylinder(fr, ft)
            nb = int(rng.choice([4, 6, 8]))
            for k in range(nb):
                a = 2 * math.pi * (k + 0.5) / nb
                rb = (self.R + fr) / 2
                fl = fl - Pos(sx * (self.L / 2 - ft / 2), rb * math.cos(a), rb * math.sin(a)) * Rot(0, 90, 0) \
                    * Cylinder(_u(rng, 0.25, 0.35) * (fr - self.R), ft + 2)
            body = body + fl
        body = body - Rot(0, 90, 0) * Cylinder(self.R - self.wall, self.L + 2)
        self.x0, self.x1 = -self.L / 2 + ft, self.L / 2 - ft
        self.solid = body
        self.dims = {"radius": _r(self.R), "wall": _r(self.wall), "length": _r(self.L), "flange_radius": _r(fr)}

    def site(self, rng, ax, ay):
        m = 9.0
        if self.x1 - self.x0 < 2 * (ax + m):
            return None
        x = _u(rng, self.x0 + ax + m, self.x1 - ax - m)
        th = _u(rng, 0, 2 * math.pi)
        z = np.array([0, math.cos(th), math.sin(th)])
        return Site(np.array([x, 0, 0]) + self.R * z, z, np.array([1.0, 0, 0]), self.R, False, "cylinder")

    def max_embed(self):
        return self.wall - 4


class RampBlock(Base):
    """Block with a flat top and a 20-45 deg inclined face (cast machine-tool foot, chute block)."""
    name = "ramp_block"

    def __init__(self, rng):
        self.alpha = math.radians(_u(rng, 20, 45))
        self.W = _u(rng, 90, 150)
        self.xa = _u(rng, 70, 130)
        self.s = _u(rng, 80, 130)                       # slant length of the inclined face
        run, drop = self.s * math.cos(self.alpha), self.s * math.sin(self.alpha)
        self.H = drop + _u(rng, 25, 40)
        self.Lb = self.xa + run
        prof = Plane.XZ * Polygon((0, 0), (self.Lb, 0), (self.Lb, self.H - drop), (self.xa, self.H), (0, self.H),
                                  align=None)
        self.solid = Pos(0, self.W / 2, 0) * extrude(prof, self.W / 2, both=True)
        # Plane.XZ extrudes along -y; 'both' centres it on y = 0, the shift puts it at 0..W
        self.dims = {"length": _r(self.Lb), "width": _r(self.W), "height": _r(self.H),
                     "incline_deg": _r(math.degrees(self.alpha)), "incline_length": _r(self.s)}

    def site(self, rng, ax, ay):
        m = 9.0
        rho = math.hypot(ax, ay)
        if rng.random() < 0.6:  # the inclined face (new: axis normal to a sloping face)
            d = np.array([math.cos(self.alpha), 0, -math.sin(self.alpha)])
            z = np.array([math.sin(self.alpha), 0, math.cos(self.alpha)])
            # ribs run down the slope or across it
            down = rng.random() < 0.6
            x = d if down else np.array([0, 1.0, 0])
            au, aw = (ax, ay) if down else (ay, ax)   # half extents down the slope and across it
            if self.s < 2 * (au + m) or self.W < 2 * (aw + m):
                return None
            u = _u(rng, au + m, self.s - au - m)
            y = _u(rng, aw + m, self.W - aw - m)
            o = np.array([self.xa, y, self.H]) + u * d
            return Site(o, z, x, math.inf, False, "inclined")
        if self.xa < 2 * (rho + m) or self.W < 2 * (rho + m):
            return None
        o = np.array([_u(rng, rho + m, self.xa - rho - m), _u(rng, rho + m, self.W - rho - m), self.H])
        return Site(o, np.array([0, 0, 1.0]), np.array([1.0, 0, 0]), math.inf, True, "flat")

    def max_embed(self):
        return 20.0


class ConicalCover(Base):
    """Conical cast cover: a frustum standing on a round bolted flange."""
    name = "conical_cover"

    def __init__(self, rng):
        self.R1 = _u(rng, 80, 120)
        self.R2 = _u(rng, 0.35, 0.55) * self.R1
        self.Hc = _u(rng, 55, 95)
        self.T = _u(rng, 10, 14)
        fr = self.R1 + _u(rng, 18, 26)
        fl = Cylinder(fr, self.T, align=(Align.CENTER, Align.CENTER, Align.MIN))
        nb = int(rng.choice([6, 8, 10]))
        for k in range(nb):
            a = 2 * math.pi * k / nb
            rb = (self.R1 + fr) / 2 + 2
            fl = fl - Pos(rb * math.cos(a), rb * math.sin(a), -1) * Cylinder(_u(rng, 4, 6), self.T + 2,
                                                                            align=(Align.CENTER, Align.CENTER, Align.MIN))
        cone = Pos(0, 0, self.T - 0.01) * Cone(self.R1, self.R2, self.Hc + 0.01,
                                               align=(Align.CENTER, Align.CENTER, Align.MIN))
        self.solid = fl + cone
        self.slant = math.hypot(self.R1 - self.R2, self.Hc)
        self.dims = {"bottom_radius": _r(self.R1), "top_radius": _r(self.R2), "height": _r(self.Hc),
                     "flange_radius": _r(fr), "flange_thickness": _r(self.T)}

    def site(self, rng, ax, ay):
        m = 9.0
        rho = math.hypot(ax, ay)
        if rng.random() < 0.75:  # the conical side
            if self.slant < 2 * (ax + m):
                return None
            s = _u(rng, ax + m, self.slant - ax - m)
            f = s / self.slant
            r = self.R1 + (self.R2 - self.R1) * f
            if 2 * math.pi * r < 4 * (ay + m):
                return None
            ph = _u(rng, 0, 2 * math.pi)
            radial = np.array([math.cos(ph), math.sin(ph), 0])
            up = _unit(np.array([0, 0, self.Hc]) + (self.R2 - self.R1) * radial)   # along the generator
            z = _unit(self.Hc * radial + np.array([0, 0, self.R1 - self.R2]))
            o = np.array([0, 0, self.T + self.Hc * f]) + r * radial
            return Site(o, z, up, r, False, "cone")
        if self.R2 < rho + m:
            return None
        rr = _u(rng, 0, self.R2 - rho - m)
        ph = _u(rng, 0, 2 * math.pi)
        o = np.array([rr * math.cos(ph), rr * math.sin(ph), self.T + self.Hc])
        return Site(o, np.array([0, 0, 1.0]), np.array([1.0, 0, 0]), math.inf, True, "flat")

    def max_embed(self):
        return 20.0


class DomedCover(Base):
    """Gear-box style cover: rounded flange plate with a spherical-cap dome."""
    name = "domed_cover"

    def __init__(self, rng):
        self.Wf = _u(rng, 220, 300)
        self.Lf = _u(rng, 200, 260)
        self.T = _u(rng, 10, 16)
        self.a = _u(rng, 46, max(47.0, min(self.Wf, self.Lf) / 2 - 50))
        self.hc = _u(rng, 0.35, 0.6) * self.a
        self.Rs = (self.a ** 2 + self.hc ** 2) / (2 * self.hc)
        self.zc = self.T + self.hc - self.Rs
        self.phi_rim = math.asin(self.a / self.Rs)
        plate = extrude(RectangleRounded(self.Wf, self.Lf, _u(rng, 10, 25)), self.T)
        for sx in (-1, 1):
            for sy in (-1, 1):
                plate = plate - Pos(sx * (self.Wf / 2 - 14), sy * (self.Lf / 2 - 14), -1) * Cylinder(
                    _u(rng, 4, 6.5), self.T + 2, align=(Align.CENTER, Align.CENTER, Align.MIN))
        cap = Pos(0, 0, self.zc) * Sphere(self.Rs) & Pos(0, 0, self.T - 0.01) * Box(
            2 * self.a + 10, 2 * self.a + 10, self.hc + 10, align=(Align.CENTER, Align.CENTER, Align.MIN))
        self.solid = plate + cap
        self.dims = {"width": _r(self.Wf), "length": _r(self.Lf), "thickness": _r(self.T),
                     "dome_radius": _r(self.a), "dome_height": _r(self.hc)}

    def dome_point(self, phi, az):
        z = np.array([math.sin(phi) * math.cos(az), math.sin(phi) * math.sin(az), math.cos(phi)])
        return np.array([0, 0, self.zc]) + self.Rs * z, z

    def site(self, rng, ax, ay):
        m = 9.0
        rho = math.hypot(ax, ay)
        if rng.random() < 0.5:  # on the dome, axis normal to the sphere
            dphi = (rho + m) / self.Rs
            if self.phi_rim - dphi < 0.05:
                return None
            phi = _u(rng, 0, self.phi_rim - dphi)
            az = _u(rng, 0, 2 * math.pi)
            o, z = self.dome_point(phi, az)
            x = _unit(np.cross(np.array([0, 0, 1.0]), z)) if phi > 1e-3 else np.array([1.0, 0, 0])
            return Site(o, z, x, self.Rs, True, "sphere")
        for _ in range(30):
            o = np.array([_u(rng, -self.Wf / 2 + rho + m, self.Wf / 2 - rho - m),
                          _u(rng, -self.Lf / 2 + rho + m, self.Lf / 2 - rho - m), self.T])
            corner = min(math.hypot(abs(o[0]) - (self.Wf / 2 - 14), abs(o[1]) - (self.Lf / 2 - 14)), 1e9)
            if math.hypot(o[0], o[1]) > self.a + rho + m and corner > rho + 14 and \
                    abs(o[0]) < self.Wf / 2 - rho - 12 and abs(o[1]) < self.Lf / 2 - rho - 12:
                return Site(o, np.array([0, 0, 1.0]), np.array([1.0, 0, 0]), math.inf, True, "flat")
        return None

    def max_embed(self):
        return 20.0

    def meridian_rib(self, rng):
        """A rib following the dome along a meridian: a slice of a spherical shell, t thick."""
        t = _u(rng, 4, 7)
        h = _u(rng, 10, 22)
        span = (self.phi_rim - 12.0 / self.Rs)
        length = _u(rng, 35, max(36.0, min(80.0, self.Rs * span * 0.9)))
        dphi = length / self.Rs
        if dphi > span:
            return None
        phi1 = _u(rng, 0, span - dphi)
        phi2 = phi1 + dphi
        az = _u(rng, 0, 2 * math.pi)
        e = 3.0
        shell = Sphere(self.Rs + h) - Sphere(self.Rs - e)
        slab = Box(4 * self.Rs, t, 4 * self.Rs)
        big = 3 * self.Rs
        pts = [(0, 0)] + [(big * math.sin(p), big * math.cos(p))
                          for p in np.linspace(phi1, phi2, 6)]
        wedge = extrude(Plane.XZ * Polygon(*pts, align=None), t, both=True)
        s = shell & slab & wedge
        s = Pos(0, 0, self.zc) * Rot(0, 0, math.degrees(az)) * s
        dims = {"length": _r(length), "thickness": _r(t), "height": _r(h)}
        return Feat("rib", "rib_following_dome", s, 0, 0, dims, 4)


BASES = [ValveBody, RampBlock, ConicalCover, DomedCover]


# ----------------------------------------------------------------------------------------------
# geometry helpers
# ----------------------------------------------------------------------------------------------
def _place(shape: Part, site: Site, yaw: float) -> TopoDS_Shape:
    z = _unit(site.z)
    x = _unit(site.x - np.dot(site.x, z) * z)
    c, s = math.cos(yaw), math.sin(yaw)
    y = np.cross(z, x)
    x, y = c * x + s * y, -s * x + c * y
    trsf = gp_Trsf()
    m = np.column_stack([x, y, z])
    trsf.SetValues(m[0, 0], m[0, 1], m[0, 2], site.origin[0],
                   m[1, 0], m[1, 1], m[1, 2], site.origin[1],
                   m[2, 0], m[2, 1], m[2, 2], site.origin[2])
    return BRepBuilderAPI_Transform(shape.wrapped, trsf, True).Shape()


def _faces(shape) -> list:
    out, exp = [], TopExp_Explorer(shape, TopAbs_FACE)
    while exp.More():
        out.append(as_face(exp.Current()))
        exp.Next()
    return out


def _boundary(shape) -> TopoDS_Compound:
    comp = TopoDS_Compound()
    b = BRep_Builder()
    b.MakeCompound(comp)
    for f in _faces(shape):
        b.Add(comp, f)
    return comp


def _dist(a, b) -> float:
    d = BRepExtrema_DistShapeShape(a, b)
    if not d.IsDone():
        return math.inf
    return float(d.Value())


def _n_solids(shape) -> int:
    n, exp = 0, TopExp_Explorer(shape, TopAbs_SOLID)
    while exp.More():
        n += 1
        exp.Next()
    return n


def _samples(face, k: int = 9) -> list[gp_Pnt]:
    """Up to k interior points of a face, on its surface: the surface at the UV centroids of triangles
    of its tessellation (a triangle's 3D centroid would lie off a curved face by the chord error)."""
    BRepMesh_IncrementalMesh(face, 0.2, False, 0.3, False)
    loc = TopLoc_Location()
    tri = BRep_Tool.Triangulation_s(face, loc)
    if tri is None or tri.NbTriangles() == 0 or not tri.HasUVNodes():
        return []
    srf = BRepAdaptor_Surface(face)
    idx = np.linspace(1, tri.NbTriangles(), min(k, tri.NbTriangles())).round().astype(int)
    pts = []
    for i in idx:
        n1, n2, n3 = tri.Triangle(int(i)).Get()
        uv = [tri.UVNode(n) for n in (n1, n2, n3)]
        pts.append(srf.Value(sum(q.X() for q in uv) / 3, sum(q.Y() for q in uv) / 3))
    return pts


def _on(points, boundary, box) -> bool:
    for p in points:
        if not (box[0][0] - 1 <= p.X() <= box[1][0] + 1 and box[0][1] - 1 <= p.Y() <= box[1][1] + 1
                and box[0][2] - 1 <= p.Z() <= box[1][2] + 1):
            return False
    for p in points:
        if _dist(BRepBuilderAPI_MakeVertex(p).Vertex(), boundary) > TOL:
            return False
    return True


def _bbox(shape):
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib
    b = Bnd_Box()
    BRepBndLib.Add_s(shape, b)
    p0, p1 = b.CornerMin(), b.CornerMax()
    return (p0.X(), p0.Y(), p0.Z()), (p1.X(), p1.Y(), p1.Z())


def assign(faces, base, feats) -> list[int | None] | None:
    """Owner of each face: -1 base, i feature i; None when a face has no owner or two."""
    refs = [(_boundary(s), _bbox(s)) for s in [base] + feats]
    owner: list[int | None] = []
    for f in faces:
        pts = _samples(f)
        if not pts:
            return None
        hit = [i for i, (bd, bx) in enumerate(refs) if _on(pts, bd, bx)]
        if hit and hit[0] == 0:
            owner.append(-1)
            continue
        if len(hit) == 1:
            owner.append(hit[0] - 1)
            continue
        if len(hit) > 1:
            return None
        # on no boundary: a foot fillet made after fusion; it goes to the one feature it touches
        touch = [i for i, (bd, _) in enumerate(refs[1:]) if _dist(f, bd) < TOL]
        if len(touch) != 1:
            return None
        owner.append(touch[0])
    return owner


def _edge_faces(shape):
    m = IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(shape, TopAbs_EDGE, TopAbs_FACE, m)
    return m


def foot_fillets(shape, faces, owner, feats_r) -> tuple[TopoDS_Shape, set[int]]:
    """Round the edges where a chosen feature meets the base (after fusion, like a pattern maker).

    Returns the shape and the features that got their fillet (an impossible blend is left out)."""
    fmap = IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_FACE, fmap)
    own = {}
    for f, o in zip(faces, owner):
        own[fmap.FindIndex(f)] = o
    em = _edge_faces(shape)
    per_feat: dict[int, list] = {}
    for i in range(1, em.Extent() + 1):
        lst = em.FindFromIndex(i)
        adj = []
        for fsh in lst:
            adj.append(own.get(fmap.FindIndex(fsh)))
        if len(adj) == 2 and -1 in adj:
            other = adj[0] if adj[1] == -1 else adj[1]
            if other is not None and other >= 0 and feats_r.get(other, 0) > 0:
                per_feat.setdefault(other, []).append(em.FindKey(i))
    result, done = shape, set()
    for fi in sorted(per_feat):
        mk = BRepFilletAPI_MakeFillet(result)
        # edges of 'shape' are still edges of 'result' only for the first feature; re-find them by geometry
        edges = _match_edges(result, per_feat[fi])
        if not edges:
            continue
        for e in edges:
            mk.Add(feats_r[fi], e)
        try:
            mk.Build()
        except Exception:  # OCCT raises StdFail_NotDone on an impossible blend
            continue
        if not mk.IsDone():
            continue
        cand = mk.Shape()
        if BRepCheck_Analyzer(cand).IsValid() and _n_solids(cand) == 1:
            result = cand
            done.add(fi)
    return result, done


def _match_edges(shape, edges):
    out = []
    emap = []
    exp = TopExp_Explorer(shape, TopAbs_EDGE)
    while exp.More():
        emap.append(as_edge(exp.Current()))
        exp.Next()
    for e in edges:
        for c in emap:
            if c.IsSame(e):
                out.append(c)
                break
        else:
            return []  # the edge was consumed by an earlier blend: skip this feature's fillet
    return out


def write_step(shape, path: Path) -> None:
    """Write ``shape`` as AP214 STEP in mm, without 2D parameter curves (the reader rebuilds them; the
    files are 40% smaller) and with a fixed time stamp; OCCT's global statics are put back after."""
    STEPControl_Controller.Init_s()  # creates the STEP statics: before it, SetIVal fails silently
    names = {"write.step.schema": "AP214IS", "write.step.unit": "MM"}
    old = {k: Interface_Static.CVal_s(k) for k in names}
    old_mode = Interface_Static.IVal_s("write.surfacecurve.mode")
    tmp = path.with_suffix(".tmp")
    try:
        for k, v in names.items():
            Interface_Static.SetCVal_s(k, v)
        Interface_Static.SetIVal_s("write.surfacecurve.mode", 0)
        w = STEPControl_Writer()
        with quiet_stdout():
            w.Transfer(shape, STEPControl_AsIs)
            ok = w.Write(str(tmp))
    finally:
        for k, v in old.items():
            Interface_Static.SetCVal_s(k, v)
        Interface_Static.SetIVal_s("write.surfacecurve.mode", old_mode)
    if ok != IFSelect_RetDone:
        raise RuntimeError("STEP write failed")
    text = tmp.read_text()
    # the header's time stamp would make runs differ: fix it so the same seed gives the same bytes
    text = re.sub(r"FILE_NAME\('([^']*)','[^']*'", lambda m: f"FILE_NAME('{path.name}','2026-01-01T00:00:00'",
                  text, count=1)
    # and OCCT numbers the products it writes within a process ('... translator 8.0 2'): name it the part
    text = re.sub(r"'Open CASCADE STEP translator[^']*'", f"'{path.stem}'", text)
    path.write_text(text)
    tmp.unlink()


# ----------------------------------------------------------------------------------------------
# one part
# ----------------------------------------------------------------------------------------------
def build_part(rng, want: list[str], base_cls):
    base = base_cls(rng)
    feats: list[Feat] = []
    for label in want:
        for _try in range(25):
            if label == "rib" and isinstance(base, DomedCover) and rng.random() < 0.45:
                f = base.meridian_rib(rng)
                if f is None:
                    continue
                f.placed = f.solid.wrapped
                f.dims["site"] = "sphere"
            else:
                builder = BUILDERS[label][int(rng.integers(len(BUILDERS[label])))]
                # draw the feature once to know its extent, then again with the embedding the site needs
                # (same sub-seed: same dimensions)
                seed_f = int(rng.integers(1 << 31))
                f = builder(np.random.default_rng(seed_f), 1.0)
                site = base.site(rng, f.ax, f.ay)
                if site is None:
                    continue
                e = EMBED_EXTRA
                if not math.isinf(site.rc):
                    # cylinder and cone are straight along x: only the width across bends
                    half = f.ay if site.where in ("cylinder", "cone") else math.hypot(f.ax, f.ay)
                    e += site.rc - math.sqrt(max(site.rc ** 2 - half ** 2, 1.0))
                if e > base.max_embed() or e - EMBED_EXTRA > f.max_sag:
                    continue
                f = builder(np.random.default_rng(seed_f), e)
                yaw = _u(rng, 0, 2 * math.pi) if site.free_yaw else float(rng.choice([0.0, math.pi]))
                f.placed = _place(f.solid, site, yaw)
                f.dims["site"] = site.where
            if all(_dist(f.placed, g.placed) >= GAP for g in feats):
                feats.append(f)
                break
    return base, feats


def make_part(seed: int, index: int, want: list[str], out: Path, name: str):
    for attempt in range(12):
        rng = np.random.default_rng([seed, index, attempt])
        base_cls = BASES[index % len(BASES)]  # a redraw keeps the family: the four stay balanced
        try:
            base, feats = build_part(rng, want, base_cls)
        except Exception as exc:  # an OCCT operation failed on this draw: redraw
            _why(name, attempt, f"build failed ({exc.__class__.__name__}: {exc})")
            continue
        if len(feats) < max(3, len(want) - 1):
            _why(name, attempt, f"only {len(feats)} of {len(want)} features found room")
            continue
        fused = _fuse(base.solid.wrapped, [f.placed for f in feats])
        if fused is None:
            _why(name, attempt, "fusion is not one valid solid")
            continue
        faces = _faces(fused)
        owner = assign(faces, base.solid.wrapped, [f.placed for f in feats])
        if owner is None:
            _why(name, attempt, "before fillets: a face with no owner or two")
            continue
        radii = {i: _r(_u(rng, 1.0, 2.5)) for i in range(len(feats)) if rng.random() < 0.35}
        filleted: set[int] = set()
        if radii:
            fused, filleted = foot_fillets(fused, faces, owner, radii)
        # random rigid motion of the part and of every reference solid
        trsf = gp_Trsf()
        axis = _unit(rng.normal(size=3))
        trsf.SetRotation(gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(*axis)), _u(rng, 0, 2 * math.pi))
        mv = gp_Trsf()
        mv.SetTranslation(gp_Vec(*rng.uniform(-250, 250, 3)))
        trsf = mv.Multiplied(trsf)

        def moved(s):
            return BRepBuilderAPI_Transform(s, trsf, True).Shape()

        step = out / f"{name}.step"
        write_step(moved(fused), step)
        part = load_part(step)
        base_m = moved(base.solid.wrapped)
        feats_m = [moved(f.placed) for f in feats]
        owner = assign(part.faces, base_m, feats_m)
        problem = _check(part, owner, feats)
        if problem:
            _why(name, attempt, problem)
            step.unlink()
            continue
        fmap = {"format": "ffc-features/1", "part": step.name, "units": "mm",
                "base": {"kind": base.name, "dims_mm": base.dims}, "features": []}
        for i, f in enumerate(feats):
            fa = [k + 1 for k, o in enumerate(owner) if o == i]
            d = dict(f.dims)
            if i in filleted:
                d["foot_fillet"] = radii[i]
            fmap["features"].append({"id": f"{f.label}-{i + 1}", "faces": [f"Face{n}" for n in fa],
                                     "label": f.label, "kind": f.kind, "dims_mm": d})
        (out / f"{name}.features.json").write_text(json.dumps(fmap, indent=2) + "\n")
        return fmap, attempt
    raise RuntimeError(f"{name}: no valid part in 12 attempts")


def _why(name: str, attempt: int, msg: str) -> None:
    print(f"  {name} attempt {attempt}: redraw, {msg}", file=sys.stderr, flush=True)


def _fuse(base, tools):
    args, tls = ListOfShape(), ListOfShape()
    args.Append(base)
    for t in tools:
        tls.Append(t)
    op = BRepAlgoAPI_Fuse()
    op.SetArguments(args)
    op.SetTools(tls)
    op.SetRunParallel(False)
    op.Build()
    if not op.IsDone():
        return None
    u = ShapeUpgrade_UnifySameDomain(op.Shape(), True, True, False)
    u.Build()
    res = u.Shape()
    if _n_solids(res) != 1 or not BRepCheck_Analyzer(res).IsValid():
        return None
    return res


def _check(part, owner, feats) -> str:
    if owner is None:
        return "a face with no owner or two"
    if part.n_solids != 1:
        return "not one solid"
    if -1 not in owner:
        return "no base face"
    for i, f in enumerate(feats):
        n = sum(1 for o in owner if o == i)
        if n < f.min_faces:
            return f"feature {i} has {n} faces (< {f.min_faces})"
    return ""


def plan(count: int, seed: int) -> list[list[str]]:
    """Labels wanted per part: 4-5 features, the classes dealt round-robin so they stay balanced."""
    rng = np.random.default_rng([seed, 999])
    deck: list[str] = []
    out = []
    for _ in range(count):
        n = int(rng.integers(4, 6))
        want = []
        for _k in range(n):
            if not deck:
                deck = ["boss", "rib", "other"]
                rng.shuffle(deck)
            want.append(deck.pop())
        out.append(want)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--count", type=int, default=40)
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--start", type=int, default=0, help="first part index (to resume)")
    a = ap.parse_args(argv)
    if a.count < 1:
        print("error: --count must be >= 1", file=sys.stderr)
        return 2
    a.out.mkdir(parents=True, exist_ok=True)
    wants = plan(a.count, a.seed)
    totals: dict[str, int] = {}
    t0 = time.time()
    for i in range(a.start, a.count):
        name = f"h3_{i:03d}"
        fmap, attempt = make_part(a.seed, i, wants[i], a.out, name)
        for f in fmap["features"]:
            totals[f["label"]] = totals.get(f["label"], 0) + 1
        print(f"{name} {fmap['base']['kind']:14s} {len(fmap['features'])} features "
              f"{[f['kind'] for f in fmap['features']]} (attempt {attempt}) {time.time() - t0:.0f}s", flush=True)
    print("totals", json.dumps(totals, sort_keys=True), f"{time.time() - t0:.0f}s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
