"""Test parts made with FreeCAD itself (for the workbench's tests and the GUI demo)."""

from __future__ import annotations

import os
import tempfile

import FreeCAD
import Part

from ffc_workbench import labels as L

V = FreeCAD.Vector


def plate_with_boss_and_rib():
    """A 60 x 40 x 6 plate with a cylindrical boss (r 5, h 10) and a rib (30 x 3 x 8), fused: one solid."""
    plate = Part.makeBox(60, 40, 6)
    boss = Part.makeCylinder(5, 10, V(18, 20, 6))
    rib = Part.makeBox(30, 3, 8, V(26, 18.5, 6))
    return plate.fuse([boss, rib]).removeSplitter()


def two_solids():
    """A compound of two separate solids: a block with a boss, and a cylinder."""
    a = Part.makeBox(20, 20, 5).fuse(Part.makeCylinder(3, 6, V(10, 10, 5)))
    b = Part.makeCylinder(6, 12, V(50, 0, 0))
    return Part.makeCompound([a, b])


def faces_where(shape, surface: str, zmin: float | None = None) -> list[int]:
    """1-based numbers of faces of a surface type (optionally with centre z above zmin)."""
    out = []
    for i, f in enumerate(shape.Faces):
        if L.surface_name(f) == surface and (zmin is None or f.CenterOfMass.z > zmin):
            out.append(i + 1)
    return out


def boss_faces(shape, axis_xy=(18.0, 20.0), zmin=6.0) -> list[int]:
    """Faces of the boss of :func:`plate_with_boss_and_rib`: its side (cylinder) and top (plane)."""
    out = []
    for i, f in enumerate(shape.Faces):
        c = f.CenterOfMass
        near = abs(c.x - axis_xy[0]) < 1e-6 and abs(c.y - axis_xy[1]) < 1e-6
        if near and c.z > zmin + 1e-6 and L.surface_name(f) in ("cylinder", "plane"):
            out.append(i + 1)
    return out


def rib_faces(shape) -> list[int]:
    """Faces of the rib (everything above the plate's top that is not the boss)."""
    boss = set(boss_faces(shape))
    out = []
    for i, f in enumerate(shape.Faces):
        bb = f.BoundBox
        if bb.ZMin >= 6 - 1e-9 and bb.XMin >= 26 - 1e-9 and (i + 1) not in boss and f.Area < 400:
            out.append(i + 1)
    return out


def tmpdir(name: str) -> str:
    base = os.environ.get("FFC_TEST_TMP") or tempfile.mkdtemp(prefix="ffc-fc-test-")
    d = os.path.join(base, name)
    os.makedirs(d, exist_ok=True)
    return d
