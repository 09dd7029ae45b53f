"""Triangle meshes as NumPy arrays: the hand-off between the CAD adapter and the descriptors.

Nothing here imports a CAD kernel.
"""

from ffc_cad.mesh.surface import SurfaceMesh, edge_lengths, unique_edges, vertex_normals

__all__ = ["SurfaceMesh", "edge_lengths", "unique_edges", "vertex_normals"]
