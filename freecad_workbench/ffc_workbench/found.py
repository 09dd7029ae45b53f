"""Feature groups proposed by ``ffc extract`` (the *Find features* command), stored on the object.

One string-list property (group ``FFC``), saved with the ``.FCStd``: ``FFCFound`` =
``["Face3,Face7,Face9", ...]``, one entry per proposed feature, in the order ``ffc extract`` gave
them. The user reviews them one by one (each is selected in turn), may replace one by the current
selection, and classifies them all at once; nothing here talks to the GUI.

Review colours are neutral (greys and muted tints, never a class colour), one per group, so that two
neighbouring groups can be told apart before anything is classified.
"""

from __future__ import annotations

import colorsys

from ffc_workbench import labels as L

FOUND_PROP = "FFCFound"
OUTLINE_WIDTH = 3.0
OUTLINE_COLOUR = (0.10, 0.10, 0.12)


def parse_group(text: str) -> list[int]:
    """``"Face3,Face7"`` -> ``[3, 7]``. Raises ValueError on anything else."""
    out = []
    for part in str(text).split(","):
        s = part.strip()
        if not s.startswith("Face") or not s[4:].isdigit() or int(s[4:]) < 1:
            raise ValueError(f"bad face name {s!r} in {FOUND_PROP}")
        out.append(int(s[4:]))
    return out


def stored_found(obj) -> list[list[int]]:
    """The proposed groups stored on ``obj`` (empty when none)."""
    if FOUND_PROP not in obj.PropertiesList:
        return []
    return [parse_group(t) for t in getattr(obj, FOUND_PROP) if str(t).strip()]


def store_found(obj, groups: list[list[int]]) -> None:
    """Store ``groups`` (1-based face numbers), replacing what was there."""
    if FOUND_PROP not in obj.PropertiesList:
        obj.addProperty("App::PropertyStringList", FOUND_PROP, L.GROUP,
                        "Feature groups proposed by ffc extract (FFC > Find features), one per entry")
    setattr(obj, FOUND_PROP, [",".join(f"Face{n}" for n in sorted(g)) for g in groups])


def replace_group(obj, index: int, faces: list[int]) -> list[list[int]]:
    """Replace group ``index`` by ``faces`` (a face in another group moves here). Returns the groups."""
    groups = stored_found(obj)
    if not 0 <= index < len(groups):
        raise ValueError(f"{obj.Label} has no proposed feature {index + 1}")
    new = sorted(set(int(n) for n in faces))
    if not new:
        raise ValueError("no faces selected")
    n_faces = len(obj.Shape.Faces)
    if any(not 1 <= n <= n_faces for n in new):
        raise ValueError(f"{obj.Label} has only {n_faces} faces")
    groups = [[n for n in g if n not in new] for g in groups]
    groups[index] = new
    store_found(obj, groups)
    return groups


def review_colour(k: int) -> tuple[float, float, float]:
    """Neutral colour of group ``k``: muted hues (saturation 0.18-0.28) stepped by the golden angle,
    lightness alternating, so neighbours differ; far from the saturated class colours."""
    h = (0.11 + k * 0.381966) % 1.0
    light = (0.72, 0.58, 0.84)[k % 3]
    sat = (0.28, 0.18, 0.24)[k % 3]
    return colorsys.hls_to_rgb(h, light, sat)


def found_colours(n_faces: int, groups: list[list[int]], base) -> list[tuple[float, float, float, float]]:
    """One (r, g, b, transparency) per face: group ``k``'s faces in :func:`review_colour` (k), others ``base``."""
    out = [(float(base[0]), float(base[1]), float(base[2]), 0.0)] * n_faces
    for k, g in enumerate(groups):
        r, gg, b = review_colour(k)
        for n in g:
            if 1 <= n <= n_faces:
                out[n - 1] = (r, gg, b, 0.0)
    return out


def apply_review_colours(obj, groups: list[list[int]]) -> list | None:
    """Colour the groups for review and outline every face (thicker, dark edges). Returns the colours,
    or None without a GUI."""
    vo = getattr(obj, "ViewObject", None)
    if vo is None or not hasattr(vo, "DiffuseColor"):
        return None
    cols = found_colours(len(obj.Shape.Faces), groups, L.base_colour(obj))
    vo.DiffuseColor = cols
    if hasattr(vo, "LineWidth"):
        vo.LineWidth = OUTLINE_WIDTH
        vo.LineColor = OUTLINE_COLOUR
    return cols
