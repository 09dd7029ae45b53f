"""Base bodies (plates, curved shells, brackets, blocks, levers, thin-walled housings) and the surfaces features stand on."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import build123d as bd
import numpy as np
from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
from OCP.BRepPrimAPI import BRepPrimAPI_MakeCylinder
from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

from ffc_cad.synth.types import Family

__all__ = ["Surface", "Base", "Frame", "WallFoot", "Hub", "make_base", "MOULDED_SHARE"]

Vec = np.ndarray


def _rotate(v: Vec, axis: Vec, angle: float) -> Vec:
    """Rodrigues rotation of ``v`` about the unit ``axis``."""
    k = axis / np.linalg.norm(axis)
    return v * math.cos(angle) + np.cross(k, v) * math.sin(angle) + k * float(k @ v) * (1 - math.cos(angle))


@dataclass(frozen=True)
class Frame:
    """A point on a base surface: ``origin``, tangent ``x_dir`` (along u) and outward normal ``z_dir``."""

    origin: Vec
    x_dir: Vec
    z_dir: Vec

    def rotated(self, angle: float) -> "Frame":
        """The same point with the tangent turned by ``angle`` (radians) about the normal."""
        y = np.cross(self.z_dir, self.x_dir)
        return Frame(self.origin, math.cos(angle) * self.x_dir + math.sin(angle) * y, self.z_dir)

    def tilted(self, tilt: float, azimuth: float) -> "Frame":
        """The frame leaned by ``tilt`` (radians) towards the in-plane direction at ``azimuth``."""
        y = np.cross(self.z_dir, self.x_dir)
        axis = -math.sin(azimuth) * self.x_dir + math.cos(azimuth) * y  # perpendicular to the lean
        return Frame(self.origin, _rotate(self.x_dir, axis, tilt), _rotate(self.z_dir, axis, tilt))

    def plane(self) -> bd.Plane:
        return bd.Plane(origin=tuple(self.origin), x_dir=tuple(self.x_dir), z_dir=tuple(self.z_dir))


@dataclass
class Surface:
    """A region of the base where features may stand.

    Attributes:
        name: e.g. ``"top"``, ``"wall"``.
        polygon: convex (u, v) domain, counter-clockwise, shape (n, 2).
        frame_at: (u, v) -> :class:`Frame`; u, v are lengths in mm along the surface.
        thickness: material depth under the surface (bounds burial depth and through holes).
        curvature_radius: radius of the (convex, cylindrical) surface, None when planar.
        through_ok: whether a through hole may be drilled from this surface.
        lug_edges: polygon edges ((u, v), (u, v)) at which lugs may overhang the base.
    """

    name: str
    polygon: np.ndarray
    frame_at: Callable[[float, float], Frame]
    thickness: float
    curvature_radius: float | None = None
    through_ok: bool = True
    lug_edges: list[tuple[tuple[float, float], tuple[float, float]]] = field(default_factory=list)

    @property
    def area(self) -> float:
        x, y = self.polygon[:, 0], self.polygon[:, 1]
        return 0.5 * float(abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))

    def inner_distance(self, uv: np.ndarray) -> float:
        """Signed distance from ``uv`` to the polygon boundary (positive inside)."""
        pts = self.polygon
        best = math.inf
        for i in range(len(pts)):
            a, b = pts[i], pts[(i + 1) % len(pts)]
            e = b - a
            n = np.array([-e[1], e[0]]) / (np.linalg.norm(e) + 1e-12)  # inward for CCW
            best = min(best, float((uv - a) @ n))
        return best

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """A uniformly random point of the domain (rejection in the bounding box)."""
        lo, hi = self.polygon.min(axis=0), self.polygon.max(axis=0)
        for _ in range(200):
            p = lo + rng.random(2) * (hi - lo)
            if self.inner_distance(p) > 0:
                return p
        return self.polygon.mean(axis=0)


@dataclass
class Corner:
    """Inner corner of a bracket where gussets go: the plate top (z = 0) meets the wall face (x = 0)."""

    y_range: tuple[float, float]
    plate_depth: float  #: room along +x on the plate
    wall_height: float  #: room along +z on the wall
    plate_thickness: float
    wall_thickness: float


@dataclass(frozen=True)
class WallFoot:
    """Where a wall rises from a surface, so that bosses can stand against it (``boss-wall``).

    Attributes:
        surface: the surface the bosses stand on.
        p, q: ends of the wall's foot line in that surface's (u, v) domain; one point for a corner.
        normals: inward unit normals in (u, v) of the wall(s) meeting there (two at a corner).
        height: the wall's height above the surface.
        thickness: the wall's thickness (a boss may sink into the wall by less than this).
        walls: per normal, (name of the wall's own surface, (u, v) of the surface -> u on the wall), or None.
    """

    surface: str
    p: tuple[float, float]
    q: tuple[float, float]
    normals: tuple[tuple[float, float], ...]
    height: float
    thickness: float
    walls: tuple[tuple[str, Callable[[float, float], float]] | None, ...] = ()


@dataclass(frozen=True)
class Hub:
    """A round hub at an arm's end, where an eye ring may go (``boss-hub``).

    Attributes:
        surface: the surface the hub's top lies in.
        centre: the hub's axis in that surface's (u, v) domain.
        radius: the hub's radius.
        thickness: the arm's thickness there (from the surface down to the opposite face).
    """

    surface: str
    centre: tuple[float, float]
    radius: float
    thickness: float


@dataclass
class Base:
    """A base body and where features may go on it."""

    family: Family
    solid: bd.Shape
    surfaces: list[Surface]
    corner: Corner | None = None
    params: dict[str, float] = field(default_factory=dict)
    walls: list[WallFoot] = field(default_factory=list)
    hubs: list[Hub] = field(default_factory=list)


MOULDED_SHARE = 1 / 3  #: share of housings that are thin moulded boxes


def _rect(u0: float, u1: float, v0: float, v1: float) -> np.ndarray:
    return np.array([[u0, v0], [u1, v0], [u1, v1], [u0, v1]], dtype=float)


def _planar(origin_fn: Callable[[float, float], tuple[float, float, float]], x_dir: tuple, z_dir: tuple):
    xd, zd = np.array(x_dir, float), np.array(z_dir, float)

    def frame_at(u: float, v: float) -> Frame:
        return Frame(np.array(origin_fn(u, v), float), xd, zd)

    return frame_at


def _plate(rng: np.random.Generator) -> Base:
    lx = float(rng.uniform(70, 250))
    ly = float(np.clip(lx * rng.uniform(0.35, 1.0), 55, 250))
    t = float(rng.uniform(6, 20))
    solid: bd.Shape = bd.Pos(0, 0, -t / 2) * bd.Box(lx, ly, t)
    rc = 0.0
    poly = _rect(-lx / 2, lx / 2, -ly / 2, ly / 2)
    if rng.random() < 0.6:
        rc = float(rng.uniform(3, 0.25 * min(lx, ly)))
        solid = bd.fillet(solid.edges().filter_by(bd.Axis.Z), rc)
        hx, hy = lx / 2, ly / 2
        poly = np.array(
            [[-hx + rc, -hy], [hx - rc, -hy], [hx, -hy + rc], [hx, hy - rc], [hx - rc, hy], [-hx + rc, hy],
             [-hx, hy - rc], [-hx, -hy + rc]]
        )
    hx, hy = lx / 2 - rc, ly / 2 - rc
    lugs = [((-hx, -ly / 2), (hx, -ly / 2)), ((lx / 2, -hy), (lx / 2, hy)), ((hx, ly / 2), (-hx, ly / 2)),
            ((-lx / 2, hy), (-lx / 2, -hy))]
    top = Surface("top", poly, _planar(lambda u, v: (u, v, 0.0), (1, 0, 0), (0, 0, 1)), t, lug_edges=lugs)
    return Base(Family.PLATE, solid, [top], params={"length": lx, "width": ly, "thickness": t, "corner_r": rc})


def _shell(rng: np.random.Generator) -> Base:
    rad = float(rng.uniform(80, 300))
    arc = float(rng.uniform(60, min(250, rad * 2.0)))
    ly = float(rng.uniform(60, 250))
    t = float(rng.uniform(7, 15))
    ang = arc / rad
    x0 = gp_Dir(math.sin(-ang / 2), 0, math.cos(-ang / 2))
    ax = gp_Ax2(gp_Pnt(0, -ly / 2, 0), gp_Dir(0, 1, 0), x0)
    outer = BRepPrimAPI_MakeCylinder(ax, rad, ly, ang).Shape()
    inner = BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(0, -ly, 0), gp_Dir(0, 1, 0)), rad - t, 2 * ly).Shape()
    cut = BRepAlgoAPI_Cut(outer, inner)
    solid = bd.Solid(bd.Shape.cast(cut.Shape()).solids()[0].wrapped)

    def frame_at(u: float, v: float) -> Frame:
        phi = u / rad
        z = np.array([math.sin(phi), 0.0, math.cos(phi)])
        return Frame(rad * z + np.array([0.0, v, 0.0]), np.array([math.cos(phi), 0.0, -math.sin(phi)]), z)

    ri = rad - t

    def inner_at(u: float, v: float) -> Frame:  # concave side: the normal points at the axis
        phi = u / ri
        z = np.array([math.sin(phi), 0.0, math.cos(phi)])
        # x along +u; with the normal reversed, +v runs along -y (keeps the (u, v) domain right-handed)
        return Frame(ri * z + np.array([0.0, -v, 0.0]), np.array([math.cos(phi), 0.0, -math.sin(phi)]), -z)

    outer_s = Surface("outer", _rect(-arc / 2, arc / 2, -ly / 2, ly / 2), frame_at, t, curvature_radius=rad)
    # the same burial rule holds on the concave side (the outer wall then rises towards the foot's rim)
    inner_s = Surface("inner", _rect(-arc * ri / rad / 2, arc * ri / rad / 2, -ly / 2, ly / 2), inner_at, t,
                      curvature_radius=ri)
    surfaces = [outer_s, inner_s] if rng.random() < 0.6 else [outer_s]
    return Base(Family.SHELL, solid, surfaces, params={"radius": rad, "arc": arc, "length": ly, "thickness": t})


def _bracket(rng: np.random.Generator) -> Base:
    lx = float(rng.uniform(50, 180))
    ly = float(rng.uniform(60, 250))
    t = float(rng.uniform(6, 16))
    tw = float(rng.uniform(6, 16))
    h = float(rng.uniform(40, 150))
    plate = bd.Pos(lx / 2, 0, -t / 2) * bd.Box(lx, ly, t)
    wall = bd.Pos(-tw / 2, 0, (h - t) / 2) * bd.Box(tw, ly, h + t)
    solid = plate + wall
    top = Surface("top", _rect(0, lx, -ly / 2, ly / 2), _planar(lambda u, v: (u, v, 0.0), (1, 0, 0), (0, 0, 1)), t,
                  lug_edges=[((lx, -ly / 2), (lx, ly / 2))])
    wall_s = Surface("wall", _rect(-ly / 2, ly / 2, 0, h), _planar(lambda u, v: (0.0, u, v), (0, 1, 0), (1, 0, 0)), tw)
    corner = Corner((-ly / 2, ly / 2), lx, h, t, tw)
    foot = WallFoot("top", (0.0, -ly / 2 + 8), (0.0, ly / 2 - 8), ((1.0, 0.0),), h, tw, (("wall", lambda u, v: v),))
    return Base(Family.BRACKET, solid, [top, wall_s], corner=corner,
                params={"length": lx, "width": ly, "thickness": t, "wall_thickness": tw, "wall_height": h},
                walls=[foot])


def _block(rng: np.random.Generator) -> Base:
    lx = float(rng.uniform(60, 170))
    ly = float(rng.uniform(50, 150))
    hz = float(rng.uniform(40, 110))
    solid = bd.Pos(0, 0, -hz / 2) * bd.Box(lx, ly, hz)
    top = Surface("top", _rect(-lx / 2, lx / 2, -ly / 2, ly / 2),
                  _planar(lambda u, v: (u, v, 0.0), (1, 0, 0), (0, 0, 1)), hz)
    front = Surface("front", _rect(-ly / 2, ly / 2, -hz, 0),
                    _planar(lambda u, v: (lx / 2, u, v), (0, 1, 0), (1, 0, 0)), lx, through_ok=False)
    side = Surface("side", _rect(-lx / 2, lx / 2, -hz, 0),
                   _planar(lambda u, v: (-u, ly / 2, v), (-1, 0, 0), (0, 1, 0)), ly, through_ok=False)
    return Base(Family.BLOCK, solid, [top, front, side], params={"length": lx, "width": ly, "height": hz})


def _lever(rng: np.random.Generator) -> Base:
    r1 = float(rng.uniform(14, 45))
    r2 = float(r1 * rng.uniform(0.5, 1.0))
    d = float(rng.uniform(max(r1 + r2 + 15, 60 - r1 - r2), 250 - r1 - r2))
    t = float(rng.uniform(6, 20))
    s = (r1 - r2) / d
    c = math.sqrt(1 - s * s)
    n_up, n_dn = np.array([s, c]), np.array([s, -c])
    quad = [tuple(r1 * n_up), tuple(np.array([d, 0]) + r2 * n_up), tuple(np.array([d, 0]) + r2 * n_dn),
            tuple(r1 * n_dn)]
    face = bd.make_hull(bd.Circle(r1).edges() + (bd.Pos(d, 0) * bd.Circle(r2)).edges())
    solid = bd.extrude(face, t)
    solid = bd.Pos(0, 0, -solid.bounding_box().max.Z) * solid
    a_up, a_dn = math.atan2(n_up[1], n_up[0]), math.atan2(n_dn[1], n_dn[0])
    pts = []
    for a in np.linspace(a_dn, a_up, 10):  # right hub, from the lower to the upper tangent
        pts.append([d + r2 * math.cos(a), r2 * math.sin(a)])
    for a in np.linspace(a_up, 2 * math.pi + a_dn, 14):  # left hub
        pts.append([r1 * math.cos(a), r1 * math.sin(a)])
    poly = np.array(pts) * 0.995
    lugs = [(quad[0], quad[1]), (quad[2], quad[3])]
    top = Surface("top", poly, _planar(lambda u, v: (u, v, 0.0), (1, 0, 0), (0, 0, 1)), t, lug_edges=lugs)
    hubs = [Hub("top", (0.0, 0.0), r1, t), Hub("top", (d, 0.0), r2, t)]
    return Base(Family.LEVER, solid, [top], params={"hub1_r": r1, "hub2_r": r2, "distance": d, "thickness": t},
                hubs=hubs)


def _housing(rng: np.random.Generator) -> Base:
    """A thin-walled open box: floor inside, four walls (inside and out), the outer bottom; bosses may
    stand against the inner walls and in the inner corners. A third of them are small moulded boxes with
    walls 1.5-3 mm thick (the corner screw posts of such boxes are bosses too)."""
    if rng.random() < MOULDED_SHARE:
        lx = float(rng.uniform(45, 140))
        ly = float(np.clip(lx * rng.uniform(0.4, 1.0), 35, 120))
        hh = float(rng.uniform(15, 50))
        tw = float(rng.uniform(1.5, 3))
        tf = float(rng.uniform(1.5, 3.5))
    else:
        lx = float(rng.uniform(80, 240))
        ly = float(np.clip(lx * rng.uniform(0.4, 1.0), 60, 220))
        hh = float(rng.uniform(25, 90))
        tw = float(rng.uniform(3, 8))
        tf = float(rng.uniform(4, 10))
    outer: bd.Shape = bd.Pos(0, 0, (hh - tf) / 2) * bd.Box(lx, ly, hh + tf)
    rc = 0.0
    if rng.random() < 0.5:  # round the outside corners only (the inside corners stay sharp)
        rc = float(rng.uniform(1.0, tw))
        outer = bd.fillet(outer.edges().filter_by(bd.Axis.Z), rc)
    ix, iy = lx / 2 - tw, ly / 2 - tw
    cavity = bd.Pos(0, 0, (hh + 1) / 2) * bd.Box(2 * ix, 2 * iy, hh + 1)
    solid = outer - cavity
    up, v_lo = (0, 0, 1), 2.0
    floor = Surface("floor", _rect(-ix, ix, -iy, iy), _planar(lambda u, v: (u, v, 0.0), (1, 0, 0), up), tf)
    bottom = Surface("bottom", _rect(-lx / 2 + rc, lx / 2 - rc, -ly / 2 + rc, ly / 2 - rc),
                     _planar(lambda u, v: (u, -v, -tf), (1, 0, 0), (0, 0, -1)), tf)
    out_x = Surface("outer-x", _rect(-ly / 2 + rc, ly / 2 - rc, v_lo, hh),
                    _planar(lambda u, v: (lx / 2, u, v), (0, 1, 0), (1, 0, 0)), tw)
    out_y = Surface("outer-y", _rect(-lx / 2 + rc, lx / 2 - rc, v_lo, hh),
                    _planar(lambda u, v: (-u, ly / 2, v), (-1, 0, 0), (0, 1, 0)), tw)
    in_xp = Surface("inner-x+", _rect(-iy, iy, 0.4 * hh, hh), _planar(lambda u, v: (ix, -u, v), (0, -1, 0), (-1, 0, 0)), tw)
    in_xm = Surface("inner-x-", _rect(-iy, iy, 0.4 * hh, hh), _planar(lambda u, v: (-ix, u, v), (0, 1, 0), (1, 0, 0)), tw)
    in_yp = Surface("inner-y+", _rect(-ix, ix, 0.4 * hh, hh), _planar(lambda u, v: (u, iy, v), (1, 0, 0), (0, -1, 0)), tw)
    in_ym = Surface("inner-y-", _rect(-ix, ix, 0.4 * hh, hh), _planar(lambda u, v: (-u, -iy, v), (-1, 0, 0), (0, 1, 0)), tw)
    # wall-foot lines on the floor, each with the wall's own surface and how floor (u, v) maps to its u
    w_xp = ("inner-x+", lambda u, v: -v)
    w_xm = ("inner-x-", lambda u, v: v)
    w_yp = ("inner-y+", lambda u, v: u)
    w_ym = ("inner-y-", lambda u, v: -u)
    walls = [
        WallFoot("floor", (ix, -iy + 8), (ix, iy - 8), ((-1.0, 0.0),), hh, tw, (w_xp,)),
        WallFoot("floor", (-ix, -iy + 8), (-ix, iy - 8), ((1.0, 0.0),), hh, tw, (w_xm,)),
        WallFoot("floor", (-ix + 8, iy), (ix - 8, iy), ((0.0, -1.0),), hh, tw, (w_yp,)),
        WallFoot("floor", (-ix + 8, -iy), (ix - 8, -iy), ((0.0, 1.0),), hh, tw, (w_ym,)),
    ]
    for sx, sy in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
        walls.append(WallFoot("floor", (sx * ix, sy * iy), (sx * ix, sy * iy), ((-sx, 0.0), (0.0, -sy)), hh, tw,
                              (w_xp if sx > 0 else w_xm, w_yp if sy > 0 else w_ym)))
    surfaces = [floor, bottom, out_x, out_y, in_xp, in_xm, in_yp, in_ym]
    return Base(Family.HOUSING, solid, surfaces, walls=walls,
                params={"length": lx, "width": ly, "height": hh, "wall": tw, "floor": tf, "corner_r": rc})


_BUILDERS: dict[Family, Callable[[np.random.Generator], Base]] = {
    Family.PLATE: _plate,
    Family.SHELL: _shell,
    Family.BRACKET: _bracket,
    Family.BLOCK: _block,
    Family.LEVER: _lever,
    Family.HOUSING: _housing,
}


def make_base(family: Family, rng: np.random.Generator) -> Base:
    """Build a random base body of ``family``.

    Args:
        family: which kind of body.
        rng: the part's random generator (all sizes come from it).

    Returns:
        The :class:`Base` with its solid and feature surfaces.
    """
    return _BUILDERS[family](rng)
