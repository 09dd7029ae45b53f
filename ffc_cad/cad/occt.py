"""The few OCP names that differ between OCP 7.9 (cadquery 2.8) and OCP 8.0 (build123d 0.13).

OCP 8.0 moved the NCollection template instances out of their toolkits into ``OCP.collections`` under
new names, and dropped the ``_s`` suffix of the ``TopoDS`` casts (7.9 has both spellings). Everything
else the project uses has the same name in both. Import these names from here, never from OCP
directly: ``tests/test_occt_compat.py`` fails on a renamed name used anywhere else in the repository.

``Bnd_Box``: use ``CornerMin()``/``CornerMax()`` (both builds); ``Get()`` raises in 8.0.
"""

from __future__ import annotations

from OCP.TopoDS import TopoDS, TopoDS_Edge, TopoDS_Face, TopoDS_Shape

try:  # OCP >= 8.0
    from OCP.collections import (
        IndexedDataMap_TopoDS_Shape_List_TopoDS_Shape_TopTools_ShapeMapHasher as IndexedDataMapOfShapeListOfShape,
    )
    from OCP.collections import IndexedMap_TopoDS_Shape_TopTools_ShapeMapHasher as IndexedMapOfShape
    from OCP.collections import List_TopoDS_Shape as ListOfShape
    from OCP.collections import Sequence_TDF_Label as LabelSequence

    OCP_MAJOR = 8
except ImportError:  # OCP 7.9
    from OCP.TDF import TDF_LabelSequence as LabelSequence
    from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape as IndexedDataMapOfShapeListOfShape
    from OCP.TopTools import TopTools_IndexedMapOfShape as IndexedMapOfShape
    from OCP.TopTools import TopTools_ListOfShape as ListOfShape

    OCP_MAJOR = 7

__all__ = [
    "OCP_MAJOR",
    "IndexedDataMapOfShapeListOfShape",
    "IndexedMapOfShape",
    "LabelSequence",
    "ListOfShape",
    "as_edge",
    "as_face",
]


def as_face(shape: TopoDS_Shape) -> TopoDS_Face:
    """Cast ``shape`` (a face held as a ``TopoDS_Shape``) to ``TopoDS_Face``.

    Raises:
        Standard_TypeMismatch: ``shape`` is not a face.
    """
    return TopoDS.Face(shape)


def as_edge(shape: TopoDS_Shape) -> TopoDS_Edge:
    """Cast ``shape`` (an edge held as a ``TopoDS_Shape``) to ``TopoDS_Edge``.

    Raises:
        Standard_TypeMismatch: ``shape`` is not an edge.
    """
    return TopoDS.Edge(shape)
