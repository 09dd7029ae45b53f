"""Rib builders: straight, arc and spline ribs (drafted, tapered height, variable thickness, round or
flat ridge) and triangular gussets for the corner of a bracket."""

from __future__ import annotations

import math

import build123d as bd
import numpy as np

from ffc_cad.synth.shapes import (
    SiteInfo,
    cut_slope,
    draft_ok,
    feature_size,
    kernel_safe,
    loguniform,
    prism,
    top_edges,
    try_fillet,
)
from ffc_cad.synth.types import FeatureKind, FeatureSpec

__all__ = ["build_rib", "build_gusset", "RIB_KINDS"]

RIB_KINDS = (FeatureKind.RIB_STRAIGHT, FeatureKind.RIB_ARC, FeatureKind.RIB_SPLINE)


def _centerline(kind: FeatureKind, rng: np.random.Generator, length: float) -> tuple[bd.Edge, float]:
    """The rib's path in local XY, centred on the origin, and its largest |y| deviation."""
    h = length / 2
    if kind is FeatureKind.RIB_ARC:
        sag = length * float(rng.uniform(0.08, 0.3))
        e = bd.Edge.make_three_point_arc(bd.Vector(-h, -sag / 2), bd.Vector(0, sag / 2), bd.Vector(h, -sag / 2))
        return e, sag / 2
    if kind is FeatureKind.RIB_SPLINE:
        amp = length * float(rng.uniform(0.06, 0.18))
        xs = np.linspace(-h, h, 5)
        ys = rng.uniform(-amp, amp, 5)
        ys[0] = ys[-1] = 0.0
        e = bd.Edge.make_spline([bd.Vector(float(x), float(y)) for x, y in zip(xs, ys)])
        return e, amp * 1.3
    return bd.Edge.make_line(bd.Vector(-h, 0), bd.Vector(h, 0)), 0.0


def _outline(kind: FeatureKind, path: bd.Edge, w0: float, w1: float, wmid: float) -> bd.Face:
    """Plan-view face of a rib whose half-width goes w0 -> wmid -> w1 along ``path``."""
    n = 3 if kind is not FeatureKind.RIB_SPLINE else 9
    ts = np.linspace(0.0, 1.0, n)
    left, right = [], []
    for t in ts:
        p = path.position_at(float(t))
        tan = path.tangent_at(float(t))
        nrm = bd.Vector(-tan.Y, tan.X, 0)
        w = float(np.interp(t, [0, 0.5, 1], [w0, wmid, w1]))
        left.append(p + nrm * w)
        right.append(p - nrm * w)
    if kind is FeatureKind.RIB_STRAIGHT:
        pts = [right[0], right[1], right[2], left[2], left[1], left[0]] if abs(wmid - 0.5 * (w0 + w1)) > 1e-6 else [
            right[0], right[2], left[2], left[0]]
        return bd.Face(bd.Wire.make_polygon(pts, close=True))
    if kind is FeatureKind.RIB_ARC:
        r_e = bd.Edge.make_three_point_arc(*right)
        l_e = bd.Edge.make_three_point_arc(*reversed(left))
    else:
        r_e = bd.Edge.make_spline(right)
        l_e = bd.Edge.make_spline(list(reversed(left)))
    edges = [r_e, bd.Edge.make_line(right[-1], left[-1]), l_e, bd.Edge.make_line(left[0], right[0])]
    return bd.Face(bd.Wire(edges))


@kernel_safe
def build_rib(kind: FeatureKind, rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    """Build a random rib of ``kind`` (straight, arc or spline path) that fits ``site``.

    Args:
        kind: one of :data:`RIB_KINDS`.
        rng: random generator.
        site: free space and burial depth.

    Returns:
        The feature (long along local x), or None when the site is too small.
    """
    t = float(rng.uniform(1.5, 6.0))
    bf = 0.0 if rng.random() < 0.35 else float(rng.uniform(0.5, min(4.0, 1.2 * t)))
    max_len = min(160.0, 2 * (site.space - t - bf - 1.0))
    min_len = max(15.0, 5 * t)
    if max_len < min_len:
        return None
    length = feature_size(rng, min_len, max_len)
    path, dev = _centerline(kind, rng, length)
    variable = rng.random() < 0.35
    if variable:
        f = rng.uniform(0.2, 0.5)
        w0, w1 = t / 2 * (1 + f), t / 2 * (1 - f)
        if rng.random() < 0.5:
            w0, w1 = w1, w0
        wmid = 0.5 * (w0 + w1) if rng.random() < 0.6 else max(w0, w1) * float(rng.uniform(1.0, 1.3))
        w0, w1 = max(w0, 0.75), max(w1, 0.75)
    else:
        w0 = w1 = wmid = t / 2
    wmax = max(w0, w1, wmid)
    radius = dev + wmax + bf + 0.5
    if length / 2 + radius > site.space:
        length = 2 * (site.space - radius)
        if length < min_len:
            return None
        path, dev = _centerline(kind, rng, length)
    h = float(np.clip(t * rng.uniform(1.5, 8.0), 3.0, min(45.0, 0.7 * length)))
    wmin = min(w0, w1, wmid)
    draft = 0.0 if rng.random() < 0.3 else float(rng.uniform(0.3, 3.0))
    draft = draft_ok(2 * wmin, h + site.embed, draft, 0.8)
    grow = site.embed * math.tan(math.radians(draft))
    face = _outline(kind, path, w0 + grow, w1 + grow, wmid + grow)
    solid = prism(face, -site.embed, h + site.embed, draft)
    taper = rng.random() < 0.35
    h_end = h
    if taper:
        h_end = max(2.0, h * float(rng.uniform(0.2, 0.8)))
        x0, x1 = (-length / 2, length / 2) if rng.random() < 0.5 else (length / 2, -length / 2)
        solid = cut_slope(solid, x0, h, x1, h_end)
    ridge = "flat"
    top_w = 2 * wmin - 2 * (h + site.embed) * math.tan(math.radians(draft))
    if rng.random() < 0.55 and top_w > 1.0:
        r = top_w * float(rng.uniform(0.25, 0.48))
        # OCCT is slow (seconds) and mostly fails on drafted spline ridges: two tries, undrafted only
        spline = kind is FeatureKind.RIB_SPLINE
        if not (spline and draft > 0):
            solid, used = try_fillet(solid, top_edges(solid, 0.3, 0.5 * min(h, h_end)), r, 2 if spline else 3)
        else:
            used = 0.0
        ridge = "round" if used > 0 else "flat"
    if not solid.is_valid or len(solid.solids()) != 1:
        return None
    params = {"length": length, "thickness": 2 * wmax, "thickness_min": 2 * wmin, "height": h, "height_end": h_end,
              "draft_deg": draft, "variable": bool(variable), "ridge": ridge, "base_fillet": bf}
    return FeatureSpec(kind, solid, length / 2, dev + wmax + grow + bf, bf, None, params)


@kernel_safe
def build_gusset(rng: np.random.Generator, plate_room: float, wall_room: float, plate_t: float, wall_t: float
                 ) -> FeatureSpec | None:
    """A triangular gusset in a plate/wall corner. Local frame: plate top z = 0, wall face x = 0 (wall at x < 0).

    Args:
        rng: random generator.
        plate_room, wall_room: free length along the plate (+x) and up the wall (+z).
        plate_t, wall_t: plate and wall thicknesses (the gusset is buried in both by about half).

    Returns:
        The feature, whose ``half_length``/``radius`` describe its plate footprint from x = 0 to x = a
        (``params['a']``, ``params['b']`` give the legs), or None when there is no room.
    """
    a_max, b_max = min(120.0, plate_room - 8.0), min(120.0, wall_room - 8.0)
    if a_max < 12 or b_max < 12:
        return None
    a = loguniform(rng, 12.0, a_max)
    b = float(np.clip(a * rng.uniform(0.5, 2.0), 12.0, b_max))
    t = float(rng.uniform(2.0, 7.0))
    c = float(rng.uniform(0.8, 3.0))  # flat end on the plate
    ew, ep = 0.5 * wall_t, 0.5 * plate_t
    tri = bd.Polygon((-ew, -ep), (a, -ep), (a, c), (0.0, b), (-ew, b), align=None)
    solid = bd.extrude(bd.Plane.XZ * tri, t / 2, both=True)
    ridge = "flat"
    if rng.random() < 0.45:
        hyp = [e for e in solid.edges() if e.length > 0.9 * math.hypot(a, b - c) and abs(e.center().Y) > t / 2 - 1e-3]
        solid, used = try_fillet(solid, hyp, t * float(rng.uniform(0.2, 0.45)))
        ridge = "round" if used > 0 else "flat"
    bf = 0.0 if rng.random() < 0.4 else float(rng.uniform(0.5, min(3.0, t)))
    params = {"a": a, "b": b, "thickness": t, "end_flat": c, "ridge": ridge, "base_fillet": bf}
    return FeatureSpec(FeatureKind.RIB_GUSSET, solid, a / 2, t / 2 + bf, bf, None, params)
