"""Assemble one labelled part: a base, features placed without touching, fused, blended, holed, moved."""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field

import build123d as bd
import numpy as np
from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform
from OCP.gp import gp_Pnt, gp_Quaternion, gp_Trsf, gp_Vec

from ffc_cad.synth.bases import Base, Frame, Surface, make_base
from ffc_cad.synth.bosses import build_boss
from ffc_cad.synth.casting import CASTING_BOSS_KINDS, CASTING_OTHER_KINDS, CASTING_RIB_KINDS, build_casting
from ffc_cad.synth.history import HistoryError, LabelledShape
from ffc_cad.synth.others import build_other
from ffc_cad.synth.ribs import build_gusset, build_rib
from ffc_cad.synth.shapes import SiteInfo, loguniform
from ffc_cad.synth.types import Capsule, Family, FeatureKind, FeatureSpec, Label
from ffc_cad.synth.wallboss import place_boss_on_rib, place_hub_eye, place_rib_link, place_rib_to_boss, place_wall_boss

__all__ = ["PlacedFeature", "BuiltPart", "build_part", "KIND_WEIGHTS"]

GAP = 3.0  #: minimum clearance between footprints (fillets included), mm
RIB_TO_BOSS = 0.3  #: chance that a rib and a boss of the same part come as a rib ending in the boss
RIB_LINK = 0.35  #: chance that a rib and two bosses of a part come as two bosses tied by the rib
#: share of parts built larger, and the range of that scale factor (log-uniform): one casting design is
#: made from a few centimetres to a metre, and a real casting's bosses, pads and blocks are often 100-300
#: mm across, where the families' own feature sizes stop near 50 mm
P_SCALED = 0.5
SCALE_RANGE = (1.25, 3.5)
MARGIN = 2.5  #: minimum clearance to the edge of a surface, mm
#: share of the bosses of a part whose base has wall feet or free hubs that go to those sites first
#: (moulded boxes and housings carry screw posts and bosses on their walls, rods and levers end in eyes;
#: drawn among all kinds on a surface drawn by area, they were 18 of the ninth training set's 240 bosses)
P_SITE = 0.6
SITE_ATTEMPTS = 4  #: tries at a wall foot or hub before the ordinary draw

#: relative frequency of each kind within its label (lugs, gussets, bosses against walls and eye rings on
#: hubs only where the base has such a place; of the bosses drawn for a corner of two walls, a share
#: ``wallboss.P_POST`` are posts; eye lugs and knuckles at 0.3, as an eye differs from a lug only by its
#: round end and 0.1 drew 5 of the tenth set's 240 bosses)
KIND_WEIGHTS: dict[Label, dict[FeatureKind, float]] = {
    Label.BOSS: {FeatureKind.BOSS_ROUND: 0.17, FeatureKind.BOSS_ELLIPTIC: 0.05, FeatureKind.BOSS_OBROUND: 0.06,
                 FeatureKind.BOSS_STUBBY: 0.13, FeatureKind.BOSS_LUG: 0.1, FeatureKind.BOSS_GUSSETED: 0.1,
                 FeatureKind.BOSS_CORED: 0.09, FeatureKind.BOSS_PATTERN: 0.08, FeatureKind.BOSS_SLOT: 0.09,
                 FeatureKind.BOSS_BORE: 0.05, FeatureKind.BOSS_WALL: 1.5, FeatureKind.BOSS_POLYGON: 0.06,
                 FeatureKind.BOSS_EYE: 0.3, FeatureKind.BOSS_HUB: 0.4},
    Label.RIB: {FeatureKind.RIB_STRAIGHT: 0.22, FeatureKind.RIB_ARC: 0.12, FeatureKind.RIB_SPLINE: 0.1,
                FeatureKind.RIB_GUSSET: 0.25, FeatureKind.RIB_DRAFTED: 0.15, FeatureKind.RIB_CROSS: 0.08,
                FeatureKind.RIB_TEE: 0.08, FeatureKind.RIB_NETWORK: 0.06, FeatureKind.RIB_RING: 0.08},
    Label.OTHER: {FeatureKind.OTHER_PAD: 0.14, FeatureKind.OTHER_DOME: 0.1, FeatureKind.OTHER_BUMP: 0.12,
                  FeatureKind.OTHER_RIDGE: 0.09, FeatureKind.OTHER_FRUSTUM: 0.08, FeatureKind.OTHER_PRISM: 0.09,
                  FeatureKind.OTHER_RING: 0.08, FeatureKind.OTHER_STEPPED: 0.14, FeatureKind.OTHER_GLYPH: 0.12,
                  FeatureKind.OTHER_BLOCK: 0.2, FeatureKind.OTHER_LUG: 0.1},
}


@dataclass
class PlacedFeature:
    """A feature in world coordinates (before the part's scale factor and final random motion)."""

    spec: FeatureSpec
    surface: str
    solid: bd.Shape
    hole: bd.Shape | None
    capsules: dict[str, Capsule]


@dataclass
class BuiltPart:
    """A finished part: its solid with face owners, the features, its scale factor (about the origin,
    applied first) and the final rigid motion."""

    family: Family
    base: Base
    features: list[PlacedFeature]
    labelled: LabelledShape
    motion: gp_Trsf
    params: dict[str, object] = field(default_factory=dict)
    scale: float = 1.0

    def feature_faces(self) -> dict[int, list[int]]:
        """Feature number (1-based) -> 0-based face indices of ``labelled.shape``."""
        out: dict[int, list[int]] = {}
        for i, k in enumerate(self.labelled.owner):
            if k:
                out.setdefault(k, []).append(i)
        return out

    def envelope(self, k: int) -> list:
        """Feature ``k``'s own solid (and its through-hole tool) as OCP shapes, scaled and moved like the part."""
        pf = self.features[k - 1]
        shapes = [pf.solid.wrapped] + ([pf.hole.wrapped] if pf.hole is not None else [])
        if self.scale != 1.0:
            shapes = [BRepBuilderAPI_Transform(s, _scaling(self.scale), True).Shape() for s in shapes]
        return [s.Moved(_loc(self.motion)) for s in shapes]


def _loc(trsf: gp_Trsf):
    from OCP.TopLoc import TopLoc_Location

    return TopLoc_Location(trsf)


def _kinds(label: Label, surface: Surface, base: Base) -> tuple[list[FeatureKind], np.ndarray]:
    w = dict(KIND_WEIGHTS[label])
    if not surface.lug_edges:
        w.pop(FeatureKind.BOSS_LUG, None)
    if base.corner is None or surface.name != "top":
        w.pop(FeatureKind.RIB_GUSSET, None)
    if not any(f.surface == surface.name for f in base.walls):
        w.pop(FeatureKind.BOSS_WALL, None)
    if not any(h.surface == surface.name for h in base.hubs):
        w.pop(FeatureKind.BOSS_HUB, None)
    if surface.curvature_radius is not None:
        w.pop(FeatureKind.OTHER_RIDGE, None)
    kinds = list(w)
    p = np.array([w[k] for k in kinds])
    return kinds, p / p.sum()


def _embed(surface: Surface) -> float:
    return min(0.55 * surface.thickness, 6.0)


def _free(uv: np.ndarray, obstacles: list[Capsule]) -> float:
    c = Capsule(tuple(uv), tuple(uv), 0.0)
    return min((c.distance(o) for o in obstacles), default=math.inf)


def _build(kind: FeatureKind, rng: np.random.Generator, site: SiteInfo) -> FeatureSpec | None:
    label = kind.value.split("-")[0]
    try:
        if kind in CASTING_BOSS_KINDS + CASTING_RIB_KINDS + CASTING_OTHER_KINDS:
            spec = build_casting(kind, rng, site)
        elif label == "boss":
            spec = build_boss(kind, rng, site)
        elif label == "rib":
            spec = build_rib(kind, rng, site)
        else:
            spec = build_other(kind, rng, site)
    except Exception:  # noqa: BLE001 - an OCCT construction failure: try another feature
        return None
    if spec is None or not spec.solid.is_valid or len(spec.solid.solids()) != 1:
        return None
    return spec


def _attached(base: bd.Shape, solid: bd.Shape) -> bool:
    try:
        common = base & solid
    except Exception:  # noqa: BLE001
        return False
    return common is not None and common.volume > 1e-3 * max(solid.volume, 1.0)


class _Layout:
    def __init__(self, base: Base, rng: np.random.Generator) -> None:
        self.base = base
        self.rng = rng
        self.obstacles: dict[str, list[Capsule]] = {s.name: [] for s in base.surfaces}
        self.placed: list[PlacedFeature] = []

    def _world(self, spec: FeatureSpec, frame: Frame) -> tuple[bd.Shape, bd.Shape | None]:
        plane = frame.plane()
        solid = plane * spec.solid
        hole = plane * spec.through_hole if spec.through_hole is not None else None
        return solid, hole

    def place(self, label: Label, attempts: int = 30) -> bool:
        rng = self.rng
        if label is Label.BOSS and (self.base.walls or self.base.hubs) and rng.random() < P_SITE \
                and self._site_boss():
            return True
        surfaces = self.base.surfaces
        areas = np.array([s.area for s in surfaces])
        for _ in range(attempts):
            surface = surfaces[int(rng.choice(len(surfaces), p=areas / areas.sum()))]
            kinds, p = _kinds(label, surface, self.base)
            kind = kinds[int(rng.choice(len(kinds), p=p))]
            if kind is FeatureKind.RIB_GUSSET:
                if self._gusset():
                    return True
                continue
            if kind is FeatureKind.BOSS_LUG:
                if self._lug(surface):
                    return True
                continue
            if kind is FeatureKind.BOSS_WALL:
                if place_wall_boss(self, surface, _embed(surface)):
                    return True
                continue
            if kind is FeatureKind.BOSS_HUB:
                if place_hub_eye(self, surface, _embed(surface)):
                    return True
                continue
            # best of a few candidate sites most of the time (roomier sites, larger features), else random
            n_cand = 6 if rng.random() < 0.6 else 1
            best_uv, space = None, -math.inf
            for _c in range(n_cand):
                cand = surface.sample(rng)
                room = min(surface.inner_distance(cand) - MARGIN, _free(cand, self.obstacles[surface.name]) - GAP)
                if room > space:
                    best_uv, space = cand, room
            uv = best_uv
            embed = _embed(surface)
            curved = surface.curvature_radius is not None
            # on a cylinder, long features mostly run along the axis (v), where the surface is straight
            along_axis = curved and kind.value.startswith("rib") and rng.random() < 0.7
            if curved and not along_axis:
                space = min(space, math.sqrt(2 * surface.curvature_radius * 0.6 * embed))
            if space < 4.0:
                continue
            site = SiteInfo(space, embed, surface.thickness, surface.through_ok)
            spec = _build(kind, rng, site)
            if spec is None:
                continue
            if along_axis:
                theta = float(rng.choice([0.5, 1.5]) * math.pi + rng.uniform(-0.12, 0.12))
            else:
                theta = float(rng.uniform(0, 2 * math.pi))
            if curved:  # the buried bottom must stay under the surface across the curved direction
                lateral = spec.half_length * abs(math.cos(theta)) + spec.radius
                if lateral * lateral / (2 * surface.curvature_radius) > 0.6 * embed:
                    continue
            frame = surface.frame_at(float(uv[0]), float(uv[1])).rotated(theta)
            radius = spec.radius
            if not curved and spec.half_length == 0.0 and rng.random() < 0.3:
                # lean the feature a little off the normal (pull direction not normal to the surface);
                # the low side of the foot must stay buried, and the lean widens the footprint
                tilt = float(rng.uniform(2.0, 15.0)) * math.pi / 180.0
                tilt = min(tilt, math.atan(0.5 * embed / max(spec.radius, 1e-6)))
                top = float(spec.solid.bounding_box().max.Z)
                frame = frame.tilted(tilt, float(rng.uniform(0, 2 * math.pi)))
                radius = spec.radius / math.cos(tilt) + top * math.sin(tilt)
                spec.params["tilt_deg"] = math.degrees(tilt)
            d = np.array([math.cos(theta), math.sin(theta)]) * spec.half_length
            cap = Capsule(tuple(uv - d), tuple(uv + d), radius)
            if min(surface.inner_distance(np.array(cap.p)), surface.inner_distance(np.array(cap.q))) < cap.radius + MARGIN:
                continue
            if any(cap.distance(o) < GAP for o in self.obstacles[surface.name]):
                continue
            if self._clashes(spec, frame, surface.name):
                continue
            self._add(spec, surface.name, frame, {surface.name: cap})
            return True
        return False

    def _site_boss(self) -> bool:
        """Try ``SITE_ATTEMPTS`` times a boss against a wall foot (``place_wall_boss``: against a wall, in
        a corner or a corner post) or an eye on a free hub (``place_hub_eye``), on a surface drawn
        uniformly among those that carry such a site."""
        rng = self.rng
        walls = {w.surface for w in self.base.walls}
        hubs = {h.surface for h in self.base.hubs}
        sites = [s for s in self.base.surfaces if s.name in walls | hubs]
        if not sites:
            return False
        for _ in range(SITE_ATTEMPTS):
            surface = sites[int(rng.integers(len(sites)))]
            at_wall = surface.name in walls and (surface.name not in hubs or rng.random() < 0.5)
            place = place_wall_boss if at_wall else place_hub_eye
            if place(self, surface, _embed(surface)):
                return True
        return False

    def place_pair(self, attempts: int = 8) -> bool:
        """Place a round boss and a rib that touch on a planar surface: a rib running out of the boss
        (``place_rib_to_boss``) or, as often, the boss standing against a rib (``place_boss_on_rib``)."""
        return self._on_flat(lambda: place_rib_to_boss if self.rng.random() < 0.5 else place_boss_on_rib, attempts)

    def place_link(self, attempts: int = 8) -> bool:
        """Place two round bosses tied by a straight rib on a planar surface (``place_rib_link``)."""
        return self._on_flat(lambda: place_rib_link, attempts)

    def _on_flat(self, choose: Callable[[], Callable[["_Layout", Surface, float], bool]], attempts: int) -> bool:
        """Try ``attempts`` times a placement that ``choose`` names (drawn after the surface) on a planar
        surface drawn by area."""
        flat = [s for s in self.base.surfaces if s.curvature_radius is None]
        if not flat:
            return False
        areas = np.array([s.area for s in flat])
        for _ in range(attempts):
            surface = flat[int(self.rng.choice(len(flat), p=areas / areas.sum()))]
            if choose()(self, surface, _embed(surface)):
                return True
        return False

    def _clashes(self, spec: FeatureSpec, frame: Frame, surface: str) -> bool:
        """Whether the feature would come within GAP of a feature on another surface (e.g. across the
        inside corner of a housing, where footprints on different surfaces cannot see each other)."""
        others = [f for f in self.placed if f.surface != surface]
        if not others:
            return False
        solid, _ = self._world(spec, frame)
        box = solid.bounding_box()
        for f in others:
            fb = f.solid.bounding_box()
            if (box.min.X > fb.max.X + GAP or fb.min.X > box.max.X + GAP or box.min.Y > fb.max.Y + GAP
                    or fb.min.Y > box.max.Y + GAP or box.min.Z > fb.max.Z + GAP or fb.min.Z > box.max.Z + GAP):
                continue
            try:
                if solid.distance(f.solid) < GAP:
                    return True
            except Exception:  # noqa: BLE001 - when OCCT cannot tell, keep them apart
                return True
        return False

    def _add(self, spec: FeatureSpec, surface: str, frame: Frame, caps: dict[str, Capsule]) -> None:
        solid, hole = self._world(spec, frame)
        for name, cap in caps.items():
            self.obstacles[name].append(cap)
        self.placed.append(PlacedFeature(spec, surface, solid, hole, caps))

    def _lug(self, surface: Surface) -> bool:
        rng = self.rng
        (a, b) = surface.lug_edges[int(rng.integers(len(surface.lug_edges)))]
        a, b = np.array(a, float), np.array(b, float)
        e = b - a
        length = float(np.linalg.norm(e))
        if length < 20:
            return False
        t = float(rng.uniform(0.15, 0.85))
        edge_pt = a + t * e
        out = np.array([e[1], -e[0]]) / length  # outward for a CCW polygon
        free = min(_free(edge_pt, self.obstacles[surface.name]) - GAP, 0.3 * length)
        if free < 6:
            return False
        embed = surface.thickness * float(rng.uniform(0.3, 0.75))
        spec = build_boss(FeatureKind.BOSS_LUG, rng, SiteInfo(free * 0.7, embed, surface.thickness, surface.through_ok))
        if spec is None:
            return False
        r = spec.radius - spec.base_fillet
        centre = edge_pt + out * r * float(rng.uniform(0.15, 0.6))
        cap = Capsule(tuple(centre), tuple(centre), spec.radius)
        if any(cap.distance(o) < GAP for o in self.obstacles[surface.name]):
            return False
        frame = surface.frame_at(float(centre[0]), float(centre[1])).rotated(float(rng.uniform(0, 2 * math.pi)))
        spec.params["overhang"] = True
        self._add(spec, surface.name, frame, {surface.name: cap})
        return True

    def _gusset(self) -> bool:
        rng = self.rng
        c = self.base.corner
        if c is None:
            return False
        y = float(rng.uniform(c.y_range[0] + 10, c.y_range[1] - 10))
        spec = build_gusset(rng, c.plate_depth, c.wall_height, c.plate_thickness, c.wall_thickness)
        if spec is None:
            return False
        a, b = spec.params["a"], spec.params["b"]
        cap_top = Capsule((0.0, y), (a, y), spec.radius)
        cap_wall = Capsule((y, 0.0), (y, b), spec.radius)
        if abs(y) + spec.radius + MARGIN > (c.y_range[1] - c.y_range[0]) / 2:
            return False
        if any(cap_top.distance(o) < GAP for o in self.obstacles["top"]):
            return False
        if any(cap_wall.distance(o) < GAP for o in self.obstacles["wall"]):
            return False
        frame = Frame(np.array([0.0, y, 0.0]), np.array([1.0, 0, 0]), np.array([0, 0, 1.0]))
        self._add(spec, "corner", frame, {"top": cap_top, "wall": cap_wall})
        return True


def _random_motion(rng: np.random.Generator) -> gp_Trsf:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    trsf = gp_Trsf()
    trsf.SetRotation(gp_Quaternion(float(q[0]), float(q[1]), float(q[2]), float(q[3])))
    move = gp_Trsf()
    move.SetTranslation(gp_Vec(*(float(v) for v in rng.uniform(-100, 100, 3))))
    return move.Multiplied(trsf)


def _random_scale(rng: np.random.Generator) -> float:
    """1 for a share ``1 - P_SCALED`` of the parts, else log-uniform in ``SCALE_RANGE``."""
    return loguniform(rng, *SCALE_RANGE) if rng.random() < P_SCALED else 1.0


def _scaling(factor: float) -> gp_Trsf:
    trsf = gp_Trsf()
    trsf.SetScale(gp_Pnt(0.0, 0.0, 0.0), factor)
    return trsf


def build_part(family: Family, rng: np.random.Generator, labels: list[Label] | None = None) -> BuiltPart:
    """Build one part.

    Args:
        family: base family.
        rng: the part's random generator (everything is drawn from it, in a fixed order).
        labels: the features wanted, in order (None: 3-7 features of random labels).

    Returns:
        The part; ``params['missing']`` lists requested labels that did not fit.

    Raises:
        HistoryError: a boolean or check failed (retry with another generator).
    """
    base = make_base(family, rng)
    if labels is None:
        n = int(rng.integers(3, 8))
        labels = [Label(v) for v in rng.choice([lab.value for lab in Label], size=n, p=[0.37, 0.37, 0.26])]
    layout = _Layout(base, rng)
    missing: list[Label] = []
    pending = list(labels)
    while pending:
        lab = pending.pop(0)
        # a rib and two bosses still to place may come as the bosses tied by the rib (the three touch)
        if lab in (Label.RIB, Label.BOSS):
            rest = [Label.BOSS, Label.BOSS] if lab is Label.RIB else [Label.RIB, Label.BOSS]
            if all(pending.count(x) >= rest.count(x) for x in rest) and rng.random() < RIB_LINK \
                    and layout.place_link():
                for x in rest:
                    pending.remove(x)
                continue
        # a rib and a later boss may come as a rib running out of the boss (the pair touches)
        if lab is Label.RIB and Label.BOSS in pending and rng.random() < RIB_TO_BOSS and layout.place_pair():
            pending.remove(Label.BOSS)
            continue
        if not layout.place(lab):
            missing.append(lab)
    feats = [f for f in layout.placed if _attached(base.solid, f.solid)]
    missing += [f.spec.label for f in layout.placed if f not in feats]
    if not feats:
        raise HistoryError("no feature fitted")
    ls = LabelledShape.fuse(base.solid.wrapped, [f.solid.wrapped for f in feats])
    for k, f in enumerate(feats, start=1):
        if f.spec.base_fillet > 0:
            ls, used = ls.fillet_foot(k, f.spec.base_fillet)
            f.spec.params["base_fillet"] = used
    ls = ls.cut_holes({k: f.hole.wrapped for k, f in enumerate(feats, start=1) if f.hole is not None})
    motion = _random_motion(rng)
    # drawn last, so that a scaled part is the same design as it would be unscaled
    scale = _random_scale(rng)
    if scale != 1.0:
        ls = ls.transformed(_scaling(scale))
    ls = ls.transformed(motion)
    counts = Counter(ls.owner)
    for k in range(1, len(feats) + 1):
        if counts.get(k, 0) == 0:
            raise HistoryError(f"feature {k} has no face")
    return BuiltPart(family, base, feats, ls, motion, {"missing": [m.value for m in missing]}, scale)
