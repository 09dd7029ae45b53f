"""Placement of bosses that stand against a wall or in the corner of two walls (``boss-wall``).

The boss axis is set closer to the wall than the boss radius, so the boss merges into the wall as cast
bosses do; it sinks into the wall by less than the wall's thickness (it never breaks through), and it
reserves room on the floor and on the wall(s) so that no other feature touches it.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ffc_cad.synth.casting import build_wall_boss
from ffc_cad.synth.shapes import SiteInfo
from ffc_cad.synth.types import Capsule

if TYPE_CHECKING:
    from ffc_cad.synth.assemble import _Layout
    from ffc_cad.synth.bases import Surface

__all__ = ["place_wall_boss", "GAP"]

GAP = 3.0  #: clearance to other features' footprints, mm (as in assemble)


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
    foot = feet[int(rng.integers(len(feet)))]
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
    caps: dict[str, Capsule] = {surface.name: Capsule(tuple(centre), tuple(centre), a)}
    for n, wall in zip(foot.normals, foot.walls):
        if wall is None:
            continue
        name, to_u = wall
        u = float(to_u(float(centre[0]), float(centre[1])))
        caps[name] = Capsule((u, 0.0), (u, spec.params["height"]), a)
    for name, cap in caps.items():
        if any(cap.distance(o) < GAP for o in layout.obstacles.get(name, [])):
            return False
    frame = surface.frame_at(float(centre[0]), float(centre[1])).rotated(float(rng.uniform(0, 2 * math.pi)))
    spec.params["corner"] = len(foot.normals) > 1
    layout._add(spec, surface.name, frame, caps)
    return True
