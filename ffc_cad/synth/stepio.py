"""Write a solid as a reproducible STEP file and map its faces to the re-read file's FaceN numbers."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
from OCP.APIHeaderSection import APIHeaderSection_MakeHeader
from OCP.BRepGProp import BRepGProp
from OCP.GProp import GProp_GProps
from OCP.IFSelect import IFSelect_RetDone
from OCP.Interface import Interface_Static
from OCP.STEPControl import STEPControl_AsIs, STEPControl_Controller, STEPControl_Writer
from OCP.TCollection import TCollection_HAsciiString
from OCP.TopoDS import TopoDS_Face, TopoDS_Shape

from ffc_cad.cad.reader import load_part, map_faces
from ffc_cad.cad._quiet import quiet_stdout  # one implementation: it flushes C stdio before restoring fd 1
from ffc_cad.errors import InputError, OutputError

__all__ = ["write_step", "face_signature", "match_faces", "quiet_stdout"]


def write_step(shape: TopoDS_Shape, path: Path, name: str) -> None:
    """Write ``shape`` to ``path`` (AP214) with a fixed header, so the same shape gives the same bytes.

    Raises:
        OutputError: the writer failed.
    """
    STEPControl_Controller.Init_s()
    Interface_Static.SetCVal_s("write.step.schema", "AP214IS")
    Interface_Static.SetCVal_s("write.step.unit", "MM")
    Interface_Static.SetCVal_s("write.step.product.name", name)
    writer = STEPControl_Writer()
    with quiet_stdout():
        writer.Transfer(shape, STEPControl_AsIs)
        header = APIHeaderSection_MakeHeader(writer.Model())
        header.SetName(TCollection_HAsciiString(name))
        header.SetTimeStamp(TCollection_HAsciiString("2000-01-01T00:00:00"))
        header.SetOriginatingSystem(TCollection_HAsciiString("ffc-cad synth"))
        header.SetAuthorValue(1, TCollection_HAsciiString("ffc-cad"))
        header.SetOrganizationValue(1, TCollection_HAsciiString("ffc-cad"))
        header.SetPreprocessorVersion(TCollection_HAsciiString("ffc-cad"))
        header.SetAuthorisation(TCollection_HAsciiString(""))
        status = writer.Write(str(path))
    if status != IFSelect_RetDone:
        raise OutputError("cannot write STEP file", path)
    # OCCT appends a per-process counter to the product name: drop it so the bytes depend on the shape only
    data = Path(path).read_bytes()
    safe = re.sub(rb"[^A-Za-z0-9_.-]", b"_", name.encode("ascii", "replace"))
    data = re.sub(rb"PRODUCT\('[^']*','[^']*'", b"PRODUCT('" + safe + b"','" + safe + b"'", data, count=1)
    Path(path).write_bytes(data)


def face_signature(face: TopoDS_Face) -> np.ndarray:
    """(cx, cy, cz, area) of a face."""
    props = GProp_GProps()
    BRepGProp.SurfaceProperties_s(face, props)
    c = props.CentreOfMass()
    return np.array([c.X(), c.Y(), c.Z(), props.Mass()])


def match_faces(memory: TopoDS_Shape, step_path: Path) -> tuple[list[int], object]:
    """For each face of the re-read STEP (``load_part`` order), the index of the in-memory face.

    Args:
        memory: the shape that was written.
        step_path: the written file.

    Returns:
        (``index[i]`` = 0-based in-memory face index of ``Face{i+1}``, the re-read ``CadPart``).

    Raises:
        ValueError: the file does not re-read as a solid, or the faces do not pair up one-to-one by
            centroid and area.
    """
    try:
        with quiet_stdout():
            part = load_part(step_path)
    except InputError as exc:  # e.g. the re-read file holds no solid: the caller retries the part
        raise ValueError(f"the written STEP does not re-read: {exc}") from None
    mem = np.array([face_signature(f) for f in map_faces(memory)])
    got = np.array([face_signature(f) for f in part.faces])
    if len(mem) != len(got):
        raise ValueError(f"face count changed on re-reading: {len(mem)} -> {len(got)}")
    index: list[int] = []

    def close(a: np.ndarray, b: np.ndarray) -> bool:
        size = math.sqrt(max(a[3], b[3], 1e-9))
        return bool(np.linalg.norm(a[:3] - b[:3]) <= 0.2 + 0.05 * size
                    and abs(a[3] - b[3]) <= max(0.5, 0.01 * max(a[3], b[3])))

    for i, s in enumerate(got):
        # identity order first (the usual case), nearest centroid otherwise
        cand = i if close(mem[i], s) else int(np.argmin(np.linalg.norm(mem[:, :3] - s[:3], axis=1)))
        if not close(mem[cand], s):
            raise ValueError(f"Face{i + 1} of the re-read STEP has no in-memory twin")
        index.append(cand)
    if len(set(index)) != len(index):
        raise ValueError("two re-read faces matched the same in-memory face")
    return index, part
