"""Sliver faces: faces too small for the wanted mesh to notice.

A B-rep often has tiny patches where fillets meet (0.1 mm2 of a torus at a rib's corner on a generated
part). A mesher that cannot mesh one would otherwise lose the whole feature; one that meshes face by face
leaves it out instead, since it cannot change a descriptor.
"""

from __future__ import annotations

from OCP.BRepGProp import BRepGProp
from OCP.GProp import GProp_GProps
from OCP.TopoDS import TopoDS_Face

__all__ = ["face_area", "negligible_face"]


def face_area(face: TopoDS_Face) -> float:
    """The face's area (mm2)."""
    props = GProp_GProps()
    BRepGProp.SurfaceProperties_s(face, props)
    return float(props.Mass())


def negligible_face(face: TopoDS_Face, target_edge_mm: float) -> bool:
    """Whether ``face`` is smaller than two triangles of a mesh with edges ``target_edge_mm`` long
    (its area below the edge length squared)."""
    return abs(face_area(face)) < target_edge_mm * target_edge_mm
