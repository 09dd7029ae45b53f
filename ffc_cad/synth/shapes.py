"""Small build123d helpers shared by the feature builders (all in the feature's local frame)."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, Callable, TypeVar

import build123d as bd
import numpy as np

__all__ = ["kernel_safe", "SiteInfo", "prism", "loguniform", "feature_size", "try_fillet", "try_chamfer", "chamfer_top", "top_edges", "cut_slope", "draft_ok",
           "hole_tool", "socket_sides"]


@dataclass(frozen=True)
class SiteInfo:
    """What a builder must know about where its feature will stand.

    Attributes:
        space: free radius (mm) around the site; the footprint (plus base fillet) must fit in it.
        embed: how deep the solid is buried below the surface (z = -embed).
        thickness: material depth below the surface (through holes go a little further).
        through_ok: whether through holes are allowed here.
    """

    space: float
    embed: float
    thickness: float
    through_ok: bool = True


def loguniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    """A log-uniform sample in [lo, hi] (hi is raised to lo when smaller)."""
    hi = max(hi, lo)
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


F = TypeVar("F", bound=Callable[..., Any])


def kernel_safe(fn: F) -> F:
    """Make a feature builder return None (try another feature) when OCCT raises."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            spec = fn(*args, **kwargs)
        except Exception:  # noqa: BLE001 - Standard_Failure & co. are ordinary for random geometry
            return None
        if spec is not None and (not spec.solid.is_valid or len(spec.solid.solids()) != 1):
            return None
        return spec

    return wrapper  # type: ignore[return-value]


def feature_size(rng: np.random.Generator, lo: float, hi: float) -> float:
    """A size in [lo, hi]: log-uniform (many small) or uniform in the upper part (fill the room), 50/50,
    so that small and large features are both common."""
    hi = max(hi, lo)
    if rng.random() < 0.5:
        return loguniform(rng, lo, hi)
    return float(rng.uniform(lo + 0.35 * (hi - lo), hi))


def prism(face: bd.Sketch | bd.Face, z0: float, height: float, taper_deg: float = 0.0) -> bd.Part:
    """Extrude a local-XY ``face`` from ``z = z0`` up by ``height`` with a draft ``taper_deg`` (inward).

    OCCT's drafted prism rejects some outlines (e.g. arc-bounded ones); those are lofted (ruled) between
    the outline and its inward offset instead, which gives the same drafted walls.
    """
    if abs(taper_deg) < 1e-9:
        return bd.Pos(0, 0, z0) * bd.extrude(face, height)
    try:
        out = bd.extrude(face, height, taper=taper_deg)
        if out.is_valid and out.volume > 0:
            return bd.Pos(0, 0, z0) * out
    except Exception:  # noqa: BLE001 - fall back to the loft below
        pass
    inset = height * math.tan(math.radians(taper_deg))
    f0 = face.faces()[0] if not isinstance(face, bd.Face) else face
    f1 = bd.offset(f0, -inset, kind=bd.Kind.INTERSECTION)
    f1 = f1.faces()[0] if not isinstance(f1, bd.Face) else f1
    solid = bd.Solid.make_loft([f0.outer_wire(), bd.Pos(0, 0, height) * f1.outer_wire()], ruled=True)
    return bd.Pos(0, 0, z0) * solid


def draft_ok(width: float, height: float, draft_deg: float, min_top: float) -> float:
    """The largest draft <= ``draft_deg`` that leaves at least ``min_top`` of ``width`` at ``height``."""
    if width <= min_top:
        return 0.0
    limit = math.degrees(math.atan((width - min_top) / (2.0 * max(height, 1e-6))))
    return max(0.0, min(draft_deg, limit * 0.95))


def top_edges(solid: bd.Shape, min_normal_z: float = 0.5, min_z: float = 1e-3) -> list[bd.Edge]:
    """Edges of the faces whose normal points up (n_z > ``min_normal_z``) above ``min_z``."""
    edges: list[bd.Edge] = []
    for f in solid.faces():
        try:
            n = f.normal_at()
        except Exception:  # noqa: BLE001 - non-planar faces without a single normal
            continue
        if n.Z > min_normal_z and f.center().Z > min_z:
            edges.extend(f.edges())
    uniq: list[bd.Edge] = []
    for e in edges:
        if not any(e.is_same(u) for u in uniq):
            uniq.append(e)
    return uniq


def try_fillet(solid: bd.Part, edges: list[bd.Edge], radius: float, tries: int = 3) -> tuple[bd.Part, float]:
    """Fillet ``edges`` by ``radius``, halving it on failure (``tries`` in all); return (solid, radius used)."""
    r = radius
    for _ in range(tries):
        if r < 0.2 or not edges:
            break
        try:
            out = solid.fillet(r, edges)
            if out.is_valid:
                return out, r
        except Exception:  # noqa: BLE001 - OCCT fillet failures are ordinary here
            pass
        r *= 0.5
    return solid, 0.0


def try_chamfer(solid: bd.Part, edges: list[bd.Edge], size: float) -> tuple[bd.Part, float]:
    """Chamfer ``edges`` by ``size`` (halved up to twice on failure); return (solid, size used)."""
    s = size
    for _ in range(3):
        if s < 0.2 or not edges:
            break
        try:
            out = solid.chamfer(s, None, edges)
            if out.is_valid:
                return out, s
        except Exception:  # noqa: BLE001
            pass
        s *= 0.5
    return solid, 0.0


def chamfer_top(solid: bd.Part, z_top: float, size: float, angle_deg: float = 45.0) -> tuple[bd.Part, float]:
    """Chamfer the rim of a flat top at ``z = z_top`` by rebuilding the last ``size`` mm as a drafted cap
    (OCCT's chamfer rejects edges between a drafted wall and a plane). Returns (solid, size used).
    """
    c = size
    for _ in range(2):
        if c < 0.2:
            break
        try:
            keep_below = bd.Pos(0, 0, z_top - c) * bd.Box(
                4000, 4000, 4000, align=(bd.Align.CENTER, bd.Align.CENTER, bd.Align.MIN))
            body = solid - keep_below
            top = max(body.faces(), key=lambda f: f.center().Z)
            cap = bd.extrude(top, c, taper=angle_deg)
            out = body + cap
            if out.is_valid and len(out.solids()) == 1 and out.bounding_box().max.Z > z_top - 1e-3:
                return out, c
        except Exception:  # noqa: BLE001
            pass
        c *= 0.5
    return solid, 0.0


def cut_slope(solid: bd.Part, x0: float, z0: float, x1: float, z1: float) -> bd.Part:
    """Remove everything above the plane through (x0, z0) and (x1, z1) (containing local y)."""
    n = np.array([-(z1 - z0), 0.0, (x1 - x0)])
    n /= np.linalg.norm(n)
    if n[2] < 0:
        n = -n
    mid = (0.5 * (x0 + x1), 0.0, 0.5 * (z0 + z1))
    big = bd.Plane(origin=mid, x_dir=(n[2], 0, -n[0]), z_dir=tuple(n)) * bd.Box(
        2000, 2000, 2000, align=(bd.Align.CENTER, bd.Align.CENTER, bd.Align.MIN)
    )
    return solid - big


def hole_tool(r: float, z_top: float, depth: float, sides: int = 0, turn_deg: float = 0.0) -> bd.Part:
    """A tool for a blind hole from ``z_top`` down by ``depth`` (1 mm proud of the top): a drill of
    radius ``r`` (``sides`` 0), or a polygonal socket (hexagonal nut trap, square socket) whose flats are
    ``r`` from the axis, turned by ``turn_deg`` about it."""
    if sides == 0:
        return bd.Pos(0, 0, z_top - depth) * bd.Cylinder(r, depth + 1.0, align=(bd.Align.CENTER,) * 2 + (bd.Align.MIN,))
    poly = bd.Rot(0, 0, turn_deg) * bd.RegularPolygon(r / math.cos(math.pi / sides), sides)
    return bd.Pos(0, 0, z_top - depth) * bd.extrude(poly, depth + 1.0)


def socket_sides(rng: np.random.Generator, p_polygonal: float) -> int:
    """0 (a round hole) or, with probability ``p_polygonal``, 6 or 4: castings and mouldings core hexagonal
    nut traps and square sockets into bosses as often as they drill them."""
    if rng.random() >= p_polygonal:
        return 0
    return int(rng.choice([6, 6, 4]))
