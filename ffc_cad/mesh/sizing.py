"""Mesh size of a feature: the target edge length, lengthened so that the vertex count stays bounded.

A near-uniform triangle mesh of edge ``h`` over area ``A`` has about ``c A / h^2`` vertices. gmsh's
Frontal-Delaunay with sizes in [0.8, 1] x h gives ``c`` = 1.16 (measured: a hollow boss of 7,730 mm2
has 36k vertices at h = 0.5 mm). Solving for the cap gives the edge length of large features.
"""

from __future__ import annotations

import math

from ffc_cad.params import Params

__all__ = ["VERTICES_PER_AREA_AT_UNIT_EDGE", "edge_length_for", "expected_vertices"]

#: c in n_vertices = c * area / h^2 (gmsh, sizes [0.8, 1] x h)
VERTICES_PER_AREA_AT_UNIT_EDGE = 1.16


def expected_vertices(area_mm2: float, edge_mm: float) -> float:
    """About how many vertices a mesh of ``area_mm2`` with edges ``edge_mm`` has."""
    return VERTICES_PER_AREA_AT_UNIT_EDGE * max(float(area_mm2), 0.0) / float(edge_mm) ** 2


def edge_length_for(area_mm2: float, params: Params) -> float:
    """The edge length for a feature of ``area_mm2`` of surface.

    Args:
        area_mm2: the feature's surface area.
        params: uses ``target_edge_mm`` and ``max_vertices``.

    Returns:
        ``max(target_edge_mm, sqrt(c * area / max_vertices))``: the target for ordinary features, and
        for large ones the edge that gives about ``max_vertices`` vertices.
    """
    if params.max_vertices <= 0:
        return float(params.target_edge_mm)
    capped = math.sqrt(VERTICES_PER_AREA_AT_UNIT_EDGE * max(float(area_mm2), 0.0) / params.max_vertices)
    return max(float(params.target_edge_mm), capped)
