"""Classification labels as the host CAD library's own attributes (CadQuery 2.8, build123d 0.13).

ffc-cad's own STEP writer (:func:`ffc_cad.api.classify` with ``out_step``) names each classified face
``ffc:<class>:<feature id>`` and colours it by class. The helpers here put the same name and colour
where CadQuery or build123d keep them, so the user's own export writes them:

- :func:`cq_assembly`: a ``cadquery.Assembly`` with one ``Assembly.addSubshape(face, name=..., color=...)``
  per classified face; ``assy.export("x.step")`` writes the labels the CadQuery way.
- :func:`build123d_faces`: build123d ``Face`` objects of the part whose ``label`` and ``color`` are set.

Neither library is imported until its helper is called (it is an extra: ``ffc-cad[cadquery]`` or
``ffc-cad[build123d]``). Colours are sRGB in 0..1, as both libraries' ``Color(r, g, b)`` take them.
"""

from __future__ import annotations

from typing import Any

from ffc_cad.classes import colour_for, face_name_for
from ffc_cad.extras import Extra, require
from ffc_cad.featuremap import parse_face_name
from ffc_cad.report import ClassificationReport

__all__ = ["build123d_faces", "cq_assembly", "face_labels"]

RGB = tuple[float, float, float]


def face_labels(report: ClassificationReport) -> dict[int, tuple[str, RGB]]:
    """``{FaceN: (face name, sRGB colour)}`` of every classified face of a B-rep report.

    Args:
        report: the result of :func:`ffc_cad.classify` on a B-rep part.

    Returns:
        the name ``ffc:<class>:<feature id>`` and the class colour for each face, sorted by ``FaceN``.
    """
    out: dict[int, tuple[str, RGB]] = {}
    for res in report.features:
        if res.label is None:  # a feature that could not be classified stays unnamed and uncoloured
            continue
        for name in res.faces:
            out[parse_face_name(name)] = (face_name_for(res.label, res.id), colour_for(res.label))
    return dict(sorted(out.items()))


def _faces_to_label(part: Any, report: ClassificationReport) -> tuple[Any, list[tuple[Any, str, RGB]]]:
    """The loaded part and ``[(TopoDS_Face, name, rgb)]`` of its classified faces, in ``FaceN`` order."""
    from ffc_cad.api import _as_part  # the same object -> FaceN mapping that classify used
    from ffc_cad.errors import InputError

    cad = _as_part(part)
    labels = face_labels(report)
    missing = [n for n in labels if not 1 <= n <= cad.n_faces]
    if missing:
        raise InputError(f"the report names Face{missing[0]}, but the part has only {cad.n_faces} faces", cad.path)
    return cad, [(cad.face(n), name, rgb) for n, (name, rgb) in labels.items()]


def cq_assembly(part: Any, report: ClassificationReport, name: str = "part") -> Any:
    """A CadQuery assembly of ``part`` whose classified faces carry the labels as sub-shape metadata.

    Args:
        part: what ``report`` was computed from: a ``cq.Workplane``, a cadquery ``Shape``, an OCP
            shape, a loaded ``CadPart`` or a STEP/BREP path (the ``FaceN`` of the report refer to it).
        report: the result of :func:`ffc_cad.classify` on ``part``.
        name: the assembly node's name (the STEP product name).

    Returns:
        ``cadquery.Assembly``: one node ``name`` holding the part; each classified face added with
        ``addSubshape(face, name="ffc:<class>:<id>", color=cq.Color(r, g, b))``.

    Raises:
        MissingExtra: cadquery is not installed.
        InputError: ``part`` is not a usable part, or has fewer faces than the report names.
    """
    cq = require("cadquery", Extra.CADQUERY, "a CadQuery assembly")
    cad, faces = _faces_to_label(part, report)
    assy = cq.Assembly(cq.Shape.cast(cad.shape), name=name)
    for face, face_name, rgb in faces:
        assy.addSubshape(cq.Face(face), name=face_name, color=cq.Color(*rgb))
    return assy


def build123d_faces(part: Any, report: ClassificationReport) -> list[Any]:
    """build123d faces of ``part``, one per classified face, with ``label`` and ``color`` set.

    Args:
        part: what ``report`` was computed from (a build123d shape, an OCP shape, a ``CadPart`` or a path).
        report: the result of :func:`ffc_cad.classify` on ``part``.

    Returns:
        ``list[build123d.Face]`` in ``FaceN`` order; each wraps the part's own face (``IsSame`` holds),
        ``label`` is ``"ffc:<class>:<id>"`` and ``color`` the class colour.

    Raises:
        MissingExtra: build123d is not installed.
        InputError: ``part`` is not a usable part, or has fewer faces than the report names.
    """
    bd = require("build123d", Extra.BUILD123D, "build123d faces")
    out = []
    for face, face_name, rgb in _faces_to_label(part, report)[1]:
        out.append(bd.Face(face))
        out[-1].label, out[-1].color = face_name, bd.Color(*rgb)
    return out

