"""Class names and their display colours.

Classes are open-ended (any lower-case label in the training data); the three of the paper have fixed
colours, any other class gets a stable colour derived from its name.
"""

from __future__ import annotations

import colorsys
import hashlib
from enum import Enum

__all__ = ["FeatureClass", "CLASS_COLOURS", "colour_for", "face_name_for"]


class FeatureClass(str, Enum):
    """The classes of the paper. Others can be added by labelled samples alone."""

    BOSS = "boss"
    RIB = "rib"
    OTHER = "other"


CLASS_COLOURS: dict[str, tuple[float, float, float]] = {
    FeatureClass.BOSS.value: (0.90, 0.30, 0.20),
    FeatureClass.RIB.value: (0.20, 0.55, 0.90),
    FeatureClass.OTHER.value: (0.95, 0.75, 0.20),
}


def colour_for(label: str) -> tuple[float, float, float]:
    """RGB in 0..1 for a class: fixed for the paper's classes, else a hue hashed from the name."""
    if label in CLASS_COLOURS:
        return CLASS_COLOURS[label]
    h = int.from_bytes(hashlib.sha256(label.encode("utf-8")).digest()[:2], "big") / 65535.0
    r, g, b = colorsys.hsv_to_rgb(h, 0.65, 0.85)
    return (round(r, 4), round(g, 4), round(b, 4))


def face_name_for(label: str, feature_id: str) -> str:
    """The STEP face name written for a classified face: ``ffc:<label>:<feature id>``."""
    return f"ffc:{label}:{feature_id}"
