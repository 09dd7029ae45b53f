"""Shared vocabulary of the synthetic-part generator: labels, part families, feature kinds, specs."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import build123d as bd
import numpy as np

__all__ = ["Label", "Family", "FeatureKind", "Capsule", "FeatureSpec", "KIND_LABEL"]


class Label(str, Enum):
    """Ground-truth class of a feature (the lower-case value is what the feature map stores)."""

    BOSS = "boss"
    RIB = "rib"
    OTHER = "other"


class Family(str, Enum):
    """Base-body families: what the features stand on."""

    PLATE = "plate"  #: flat plate, rectangular or with rounded corners
    SHELL = "shell"  #: curved (cylindrical) shell segment, features on the convex side
    BRACKET = "bracket"  #: L-shaped angle: plate plus wall; gussets in the corner, features on both
    BLOCK = "block"  #: thick block, features on its top and on two side faces
    LEVER = "lever"  #: arm / lever: two hubs joined by a tapered web
    HOUSING = "housing"  #: thin-walled open box (cast housing): features inside, on walls and bottom

    @classmethod
    def parse(cls, value: "str | Family") -> "Family":
        """Return the family named ``value``; raise ``ValueError`` listing the known ones."""
        if isinstance(value, Family):
            return value
        try:
            return cls(str(value).strip().lower())
        except ValueError:
            known = ", ".join(f.value for f in cls)
            raise ValueError(f"unknown family {value!r} (known: {known})") from None


class FeatureKind(str, Enum):
    """Construction recipe of a feature; each maps to one :class:`Label`."""

    BOSS_ROUND = "boss-round"  #: cylindrical or tapered (draft 0-5 deg)
    BOSS_ELLIPTIC = "boss-elliptic"
    BOSS_OBROUND = "boss-obround"
    BOSS_STUBBY = "boss-stubby"  #: short, no hole (the paper's confusable case)
    BOSS_LUG = "boss-lug"  #: at a wall edge, overhanging it
    BOSS_GUSSETED = "boss-gusseted"  #: screw boss braced by triangular gussets
    BOSS_CORED = "boss-cored"  #: hollow: thin wall round a core of 0.55-0.85 of its diameter
    BOSS_PATTERN = "boss-pattern"  #: carries a pattern of tapped holes (maybe round a bore)
    BOSS_SLOT = "boss-slot"  #: elongated obround, 1.8-4 x as long as wide, slot or two holes
    BOSS_BORE = "boss-bore"  #: round a large bore (50-150 mm)
    BOSS_WALL = "boss-wall"  #: standing against a wall, or in the corner of two
    BOSS_POLYGON = "boss-polygon"  #: hexagonal or octagonal boss (nut seats), maybe holed
    BOSS_EYE = "boss-eye"  #: eye lug or hinge knuckle: a round end about a pin bore that runs across it
    BOSS_POST = "boss-post"  #: screw post in the corner of two walls: square, its free edge rounded, pilot hole
    BOSS_HUB = "boss-hub"  #: eye at an arm's end: a ring about a lever hub's bore, proud of the arm
    RIB_STRAIGHT = "rib-straight"
    RIB_ARC = "rib-arc"
    RIB_SPLINE = "rib-spline"
    RIB_GUSSET = "rib-gusset"  #: triangular, in the corner of plate and wall
    RIB_DRAFTED = "rib-drafted"  #: draft up to 8 deg (molding practice)
    RIB_CROSS = "rib-cross"  #: two ribs crossing (X or +)
    RIB_TEE = "rib-tee"  #: a rib T-joined to another
    RIB_NETWORK = "rib-network"  #: 2-3 parallel ribs tied by cross ribs
    RIB_RING = "rib-ring"  #: open ring wall (C-shaped, 200-320 deg), as round a bore or a boss seat
    OTHER_PAD = "other-pad"
    OTHER_DOME = "other-dome"
    OTHER_BUMP = "other-bump"  #: free-form B-spline top
    OTHER_RIDGE = "other-ridge"  #: wide, low, round-topped ridge
    OTHER_FRUSTUM = "other-frustum"  #: steep cone frustum
    OTHER_PRISM = "other-prism"  #: triangular, square or pentagonal prism (a pad), maybe holed
    OTHER_RING = "other-ring"  #: low annular flange
    OTHER_STEPPED = "other-stepped"  #: 2-3 low stacked steps
    OTHER_GLYPH = "other-glyph"  #: raised block letter or logo
    #: mounting block with drilled holes (square or tongue end, level or wedge top), or a clevis block
    #: (U-slot, cross bore)
    OTHER_BLOCK = "other-block"
    OTHER_LUG = "other-lug"  #: flat-topped lug standing out of a face, with or without a cross bore


KIND_LABEL: dict[FeatureKind, Label] = {
    k: Label.BOSS if k.value.startswith("boss") else Label.RIB if k.value.startswith("rib") else Label.OTHER
    for k in FeatureKind
}


@dataclass(frozen=True)
class Capsule:
    """A footprint in a surface's (u, v) domain: points within ``radius`` of the segment ``p``-``q``."""

    p: tuple[float, float]
    q: tuple[float, float]
    radius: float

    def distance(self, other: "Capsule") -> float:
        """Gap between the two capsules (negative when they overlap)."""
        return _seg_seg(np.array(self.p), np.array(self.q), np.array(other.p), np.array(other.q)) - (
            self.radius + other.radius
        )


def _seg_point(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    den = float(ab @ ab)
    t = 0.0 if den < 1e-12 else float(np.clip((p - a) @ ab / den, 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * ab)))


def _seg_seg(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> float:
    # 2D segments: zero if they cross, else the smallest endpoint-to-segment distance
    def orient(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> float:
        return float((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))

    o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
    if o1 * o2 < 0 and o3 * o4 < 0:
        return 0.0
    return min(_seg_point(a, c, d), _seg_point(b, c, d), _seg_point(c, a, b), _seg_point(d, a, b))


@dataclass
class FeatureSpec:
    """A feature built in its local frame (z = outward normal, foot at z = 0, buried down to z = -embed).

    Attributes:
        kind: construction recipe; ``label`` follows from it.
        solid: the protrusion, including its own top fillets/chamfers and blind holes.
        half_length, radius: footprint capsule along local x (half-length of the segment, radius).
        base_fillet: radius of the blend with the base (0 = sharp), applied after fusing.
        through_hole: a tool solid cut after fusing and filleting (through the base), or None.
        params: the sampled parameters, for the record.
    """

    kind: FeatureKind
    solid: bd.Shape
    half_length: float
    radius: float
    base_fillet: float = 0.0
    through_hole: bd.Shape | None = None
    params: dict[str, Any] = field(default_factory=dict)

    @property
    def label(self) -> Label:
        return KIND_LABEL[self.kind]
