"""Placement of bosses that merge into a wall, a corner of two walls (``boss-wall``) or a rib.

The boss axis is set closer to the wall than the boss radius, so the boss merges into the wall as cast
bosses do; it sinks into the wall by less than the wall's thickness (it never breaks through), and it
reserves room on the floor and on the wall(s) so that no other feature touches it. A boss and a rib of a
part may also come as a pair that touches: a rib running out of the boss (``place_rib_to_boss``) or a
boss standing against the side of a longer rib (``place_boss_on_rib``); two bosses and a rib may come as
two bosses tied by the rib (``place_rib_link``).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ffc_cad.synth.casting import build_corner_post, build_hub_eye, build_wall_boss
from ffc_cad.synth.shapes import SiteInfo
from ffc_cad.synth.types import Capsule, FeatureSpec

if TYPE_CHECKING:
    from ffc_cad.synth.assemble import _Layout
    from ffc_cad.synth.bases import Surface, WallFoot

__all__ = ["place_wall_boss", "place_corner_post", "place_hub_eye", "place_rib_to_boss", "place_boss_on_rib",
           "place_rib_link", "GAP", "P_CORNER", "P_POST"]

GAP = 3.0  #: clearance to other features' footprints, mm (as in assemble)
P_CORNER = 0.5  #: share of wall bosses that go into a corner of two walls (where the surface has corners)
P_POST = 0.8  #: share of bosses in a corner of two walls that are square screw posts (else round)


def _footprints(surface: str, centre: np.ndarray, radius: float, foot: "WallFoot", height: float,
                wall_radius: float) -> dict[str, Capsule]:
    """What a feature standing against the wall(s) of ``foot`` reserves: a disc of ``radius`` about
    ``centre`` on ``surface``, and on each wall's own surface a strip ``wall_radius`` wide up to ``height``
    above the foot, at the wall's u of ``centre``."""
    caps = {surface: Capsule(tuple(centre), tuple(centre), radius)}
    for wall in foot.walls:
        if wall is None:
            continue
        name, to_u = wall
        u = float(to_u(float(centre[0]), float(centre[1])))
        caps[name] = Capsule((u, 0.0), (u, height), wall_radius)
    return caps


def _clear(layout: "_Layout", caps: dict[str, Capsule]) -> bool:
    """Whether every footprint keeps ``GAP`` from the features already placed on its surface."""
    return not any(cap.distance(o) < GAP for name, cap in caps.items() for o in layout.obstacles.get(name, []))


def _buried_end(boss: FeatureSpec, t_half: float) -> tuple[float, float] | None:
    """Where a rib ``2 * t_half`` thick ends inside a round boss: (the boss's top radius, the distance of
    the rib's end from its axis: outside the hole, inside the wall), or None when the wall is too thin."""
    b_top = float(boss.params["b"]) - float(boss.params["height"]) * math.tan(math.radians(float(boss.params["draft_deg"])))
    x0 = max(float(boss.params["hole_r"]) + 0.8, 0.3 * b_top)
    return None if math.hypot(x0, t_half) > b_top - 0.4 else (b_top, x0)


def place_wall_boss(layout: "_Layout", surface: "Surface", embed: float) -> bool:
    """Try once to put a ``boss-wall`` against one of the walls rising from ``surface``.

    Args:
        layout: the part being laid out (its base, random generator, obstacles and placed features).
        surface: the surface the boss stands on (must be named by one of ``layout.base.walls``).
        embed: burial depth below the surface.

    Returns:
        True when a boss was placed.
    """
    rng = layout.rng
    feet = [w for w in layout.base.walls if w.surface == surface.name]
    if not feet:
        return False
    corners = [w for w in feet if len(w.normals) == 2]
    lines = [w for w in feet if len(w.normals) == 1]
    pick = corners if corners and (not lines or rng.random() < P_CORNER) else lines
    foot = pick[int(rng.integers(len(pick)))]
    if len(foot.normals) == 2 and rng.random() < P_POST:
        return place_corner_post(layout, surface, foot, embed)
    p, q = np.array(foot.p, float), np.array(foot.q, float)
    at = p + float(rng.random()) * (q - p)
    site = SiteInfo(min(18.0, 0.25 * foot.height + 4.0), embed, surface.thickness, False)
    spec = build_wall_boss(rng, site, foot.height)
    if spec is None:
        return False
    a = spec.radius
    # distance of the axis from each wall: inside the radius, but sunk by less than the wall thickness
    lo = max(0.15 * a, a - foot.thickness + 0.8)
    if lo >= 0.9 * a:
        return False
    centre = at.copy()
    for n in foot.normals:
        centre = centre + np.array(n) * float(rng.uniform(lo, 0.9 * a))
    caps = _footprints(surface.name, centre, a, foot, spec.params["height"], a)
    if not _clear(layout, caps):
        return False
    frame = surface.frame_at(float(centre[0]), float(centre[1])).rotated(float(rng.uniform(0, 2 * math.pi)))
    spec.params["corner"] = len(foot.normals) > 1
    layout._add(spec, surface.name, frame, caps)
    return True


def place_corner_post(layout: "_Layout", surface: "Surface", foot: "WallFoot", embed: float) -> bool:
    """Try once to put a square screw post (``boss-post``) into the corner ``foot`` of two walls.

    Args:
        layout: the part being laid out.
        surface: the surface the post stands on.
        foot: a corner (two inward wall normals) on ``surface``.
        embed: burial depth below the surface.

    Returns:
        True when a post was placed.
    """
    rng = layout.rng
    n1, n2 = (np.array(n, float) for n in foot.normals)
    theta = math.atan2(n1[1], n1[0])
    mirror = float(n1[0] * n2[1] - n1[1] * n2[0]) < 0  # local +y (normal x n1) runs against the second wall's normal
    site = SiteInfo(min(14.0, 0.3 * foot.height + 3.0), embed, surface.thickness, False)
    spec = build_corner_post(rng, site, foot.height, foot.thickness, mirror)
    if spec is None:
        return False
    side = spec.params["side"]
    corner = np.array(foot.p, float)
    centre = corner + 0.5 * side * (n1 + n2)
    caps = _footprints(surface.name, centre, spec.radius, foot, spec.params["height"], 0.5 * side + 0.5)
    if not _clear(layout, caps):
        return False
    frame = surface.frame_at(float(corner[0]), float(corner[1])).rotated(theta)
    spec.params["corner"] = True
    layout._add(spec, surface.name, frame, caps)
    return True


def place_hub_eye(layout: "_Layout", surface: "Surface", embed: float) -> bool:
    """Try once to put an eye ring (``boss-hub``) on a free hub whose top lies in ``surface``.

    Args:
        layout: the part being laid out.
        surface: the surface of the hubs' tops.
        embed: burial depth of a ring that stays on the top face.

    Returns:
        True when a ring was placed.
    """
    rng = layout.rng
    hubs = [h for h in layout.base.hubs if h.surface == surface.name]
    if not hubs:
        return False
    hub = hubs[int(rng.integers(len(hubs)))]
    spec = build_hub_eye(rng, hub.radius, hub.thickness, embed)
    if spec is None:
        return False
    cap = Capsule(hub.centre, hub.centre, spec.radius)
    if any(cap.distance(o) < GAP for o in layout.obstacles.get(surface.name, [])):
        return False  # the hub is taken, or a feature stands too close to it
    frame = surface.frame_at(*hub.centre)
    layout._add(spec, surface.name, frame, {surface.name: cap})
    return True


def place_rib_to_boss(layout: "_Layout", surface: "Surface", embed: float) -> bool:
    """Try once to put a round boss with a straight rib running out of it (two features that touch: the
    rib's end is buried in the boss wall, lower than the boss top, clear of the boss's hole).

    Args:
        layout: the part being laid out.
        surface: a planar surface.
        embed: burial depth below the surface.

    Returns:
        True when both were placed.
    """
    from ffc_cad.synth.bosses import build_boss
    from ffc_cad.synth.ribs import build_rib
    from ffc_cad.synth.shapes import cut_slope
    from ffc_cad.synth.types import FeatureKind

    rng = layout.rng
    if surface.curvature_radius is not None:
        return False
    uv = surface.sample(rng)
    room = surface.inner_distance(uv) - 2.5
    if room < 30.0:
        return False
    boss = build_boss(FeatureKind.BOSS_ROUND, rng, SiteInfo(min(14.0, 0.3 * room), embed, surface.thickness,
                                                            surface.through_ok))
    if boss is None:
        return False
    b_h = float(boss.params["height"])
    rib = build_rib(FeatureKind.RIB_STRAIGHT, rng, SiteInfo(room - boss.radius, embed, surface.thickness))
    if rib is None:
        return False
    end = _buried_end(boss, float(rib.params["thickness"]) / 2)
    if end is None:
        return False
    x0 = end[1]
    z_cut = b_h * float(rng.uniform(0.45, 0.9))
    solid = rib.solid
    if float(rib.params["height"]) > z_cut:
        solid = cut_slope(solid, -rib.half_length, z_cut, rib.half_length, z_cut)
        rib.params["height"] = z_cut
    # move the rib so that it starts at x0 inside the boss and runs out along +x
    import build123d as bd

    shift = x0 + rib.half_length
    rib.solid = bd.Pos(shift, 0, 0) * solid
    if not rib.solid.is_valid or len(rib.solid.solids()) != 1:
        return False
    theta = float(rng.uniform(0, 2 * math.pi))
    d = np.array([math.cos(theta), math.sin(theta)])
    b_cap = Capsule(tuple(uv), tuple(uv), boss.radius)
    end = uv + d * (x0 + 2 * rib.half_length)
    r_cap = Capsule(tuple(uv + d * (boss.radius + rib.radius)), tuple(end), rib.radius)
    if surface.inner_distance(end) < rib.radius + 2.5 or surface.inner_distance(uv) < boss.radius + 2.5:
        return False
    obstacles = layout.obstacles[surface.name]
    if any(c.distance(o) < GAP for c in (b_cap, r_cap) for o in obstacles):
        return False
    frame = surface.frame_at(float(uv[0]), float(uv[1])).rotated(theta)
    if layout._clashes(boss, frame, surface.name) or layout._clashes(rib, frame, surface.name):
        return False
    boss.params["rib_joined"] = True
    rib.params["ends_in_boss"] = True
    layout._add(boss, surface.name, frame, {surface.name: b_cap})
    layout._add(rib, surface.name, frame, {surface.name: r_cap})
    return True


def place_rib_link(layout: "_Layout", surface: "Surface", embed: float) -> bool:
    """Try once to put two round bosses tied by a straight rib (three features that touch: each end of
    the rib is buried in a boss wall, lower than that boss's top, clear of its hole), as the webs that
    run from a bearing hub to the corner bosses of a housing or bracket.

    The rib's top slopes from one boss's height to the other's when it stands taller than either; a
    rib lower than both keeps its own ridge (flat or round).

    Args:
        layout: the part being laid out.
        surface: a planar surface.
        embed: burial depth below the surface.

    Returns:
        True when all three were placed.
    """
    import build123d as bd

    from ffc_cad.synth.bosses import build_boss
    from ffc_cad.synth.ribs import build_rib
    from ffc_cad.synth.shapes import cut_slope
    from ffc_cad.synth.types import FeatureKind

    rng = layout.rng
    if surface.curvature_radius is not None:
        return False
    # the two bosses' sites: of a few random points with room about them, the pair farthest apart (the
    # surface is convex, so the segment between them stays on it, with at least their room about it)
    pts = [p for p in (surface.sample(rng) for _ in range(10)) if surface.inner_distance(p) >= 8.0]
    pairs = [(float(np.linalg.norm(q - p)), k, m) for k, p in enumerate(pts) for m, q in enumerate(pts) if m > k]
    if not pairs:
        return False
    length, k, m = max(pairs)
    uv, to = pts[k], pts[m]
    room = min(surface.inner_distance(uv), surface.inner_distance(to)) - 2.5
    site = SiteInfo(min(16.0, room, 0.2 * length), embed, surface.thickness, surface.through_ok)
    bosses = [build_boss(FeatureKind.BOSS_ROUND, rng, site) for _ in range(2)]
    if any(b is None for b in bosses):
        return False
    ends = []  # per boss: (its top radius, its height, the buried depth of the rib's end from its axis)
    # the rib fits between the bosses' axes, so that the far boss stays on the segment
    rib = build_rib(FeatureKind.RIB_STRAIGHT, rng, SiteInfo(0.5 * (length - bosses[0].radius - bosses[1].radius),
                                                            embed, surface.thickness))
    if rib is None:
        return False
    t_half = float(rib.params["thickness"]) / 2
    for b in bosses:
        end = _buried_end(b, t_half)
        if end is None:
            return False
        ends.append((end[0], float(b.params["height"]), end[1]))
    half = rib.half_length
    span = ends[0][2] + 2 * half + ends[1][2]  # axis to axis
    if span - ends[0][0] - ends[1][0] < max(10.0, 2 * t_half):
        return False  # the bosses would crowd the rib out
    z = [e[1] * float(rng.uniform(0.45, 0.9)) for e in ends]
    solid = rib.solid
    h = float(rib.params["height"])
    if h > min(z):
        solid = cut_slope(solid, -half, min(z[0], h), half, min(z[1], h))
        rib.params["height"] = max(min(z[0], h), min(z[1], h))
    solid = bd.Pos(ends[0][2] + half, 0, 0) * solid
    if not solid.is_valid or len(solid.solids()) != 1:
        return False
    rib.solid = solid
    # the second boss moves to the rib's far end, its through-hole tool with it
    bosses[1].solid = bd.Pos(span, 0, 0) * bosses[1].solid
    if bosses[1].through_hole is not None:
        bosses[1].through_hole = bd.Pos(span, 0, 0) * bosses[1].through_hole
    theta = math.atan2(float(to[1] - uv[1]), float(to[0] - uv[0]))
    d = np.array([math.cos(theta), math.sin(theta)])
    far = uv + d * span
    if surface.inner_distance(far) < bosses[1].radius + 2.5 or surface.inner_distance(uv) < bosses[0].radius + 2.5:
        return False
    caps = [Capsule(tuple(uv), tuple(uv), bosses[0].radius), Capsule(tuple(far), tuple(far), bosses[1].radius),
            Capsule(tuple(uv + d * (bosses[0].radius + rib.radius)), tuple(far - d * (bosses[1].radius + rib.radius)),
                    rib.radius)]
    obstacles = layout.obstacles[surface.name]
    if any(c.distance(o) < GAP for c in caps for o in obstacles):
        return False
    frame = surface.frame_at(float(uv[0]), float(uv[1])).rotated(theta)
    if any(layout._clashes(s, frame, surface.name) for s in (*bosses, rib)):
        return False
    for b in bosses:
        b.params["rib_joined"] = True
    rib.params["links_bosses"] = True
    for spec, cap in zip((*bosses, rib), caps):
        layout._add(spec, surface.name, frame, {surface.name: cap})
    return True


def place_boss_on_rib(layout: "_Layout", surface: "Surface", embed: float) -> bool:
    """Try once to put a round boss against the side of a straight rib that runs past it on both sides.

    The boss axis lies off the rib's mid-plane by about the boss radius, so the boss wall sinks into the
    rib by less than the rib's thickness: the rib stays one connected wall (its far side is untouched),
    the boss's hole stays clear of it, and the rib may be taller or lower than the boss.

    Args:
        layout: the part being laid out.
        surface: a planar surface.
        embed: burial depth below the surface.

    Returns:
        True when both were placed.
    """
    import build123d as bd

    from ffc_cad.synth.bosses import build_boss
    from ffc_cad.synth.ribs import build_rib
    from ffc_cad.synth.types import FeatureKind

    rng = layout.rng
    if surface.curvature_radius is not None:
        return False
    # the roomiest of a few sites: the rib must run past the boss on both sides
    uv = max((surface.sample(rng) for _ in range(6)), key=lambda c: float(surface.inner_distance(c)))
    room = surface.inner_distance(uv) - 2.5
    if room < 24.0:
        return False
    boss = build_boss(FeatureKind.BOSS_ROUND, rng, SiteInfo(min(14.0, 0.25 * room), embed, surface.thickness,
                                                            surface.through_ok))
    rib = build_rib(FeatureKind.RIB_STRAIGHT, rng, SiteInfo(room, embed, surface.thickness))
    if boss is None or rib is None:
        return False
    b, rh = float(boss.params["b"]), float(boss.params["hole_r"])
    t_half, half = float(rib.params["thickness"]) / 2, rib.half_length
    off = b + t_half * float(rng.uniform(-0.6, 0.5))  # rib mid-plane to boss axis: the walls overlap
    # the rib runs past the boss by at least a boss diameter (and 6 mm) on each side
    spare = half - b - max(6.0, 2.0 * b)
    if off - rh < t_half + 0.8 or spare < 0.0:
        return False
    along = float(rng.uniform(-1.0, 1.0)) * spare
    rib_solid = bd.Pos(-along, -off, 0) * rib.solid  # in the boss's frame
    if not rib_solid.is_valid or len(rib_solid.solids()) != 1:
        return False
    try:
        touches = (boss.solid & rib_solid).volume > 1e-3
        whole = len((rib_solid - boss.solid).solids()) == 1
    except Exception:  # noqa: BLE001 - OCCT could not tell: try another draw
        return False
    if not (touches and whole):
        return False
    rib.solid = rib_solid
    theta = float(rng.uniform(0, 2 * math.pi))
    rot = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
    p, q = (uv + rot @ np.array([-along + s * half, -off]) for s in (-1.0, 1.0))
    b_cap = Capsule(tuple(uv), tuple(uv), boss.radius)
    r_cap = Capsule(tuple(p), tuple(q), rib.radius)
    if min(surface.inner_distance(p), surface.inner_distance(q)) < rib.radius + 2.5:
        return False
    if any(c.distance(o) < GAP for c in (b_cap, r_cap) for o in layout.obstacles[surface.name]):
        return False
    frame = surface.frame_at(float(uv[0]), float(uv[1])).rotated(theta)
    if layout._clashes(boss, frame, surface.name) or layout._clashes(rib, frame, surface.name):
        return False
    boss.params["against_rib"] = True
    rib.params["carries_boss"] = True
    layout._add(boss, surface.name, frame, {surface.name: b_cap})
    layout._add(rib, surface.name, frame, {surface.name: r_cap})
    return True
