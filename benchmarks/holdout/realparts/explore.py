#!/usr/bin/env python
"""Helper used while hand-labelling: per face type, radius, bbox and neighbours (FaceN numbers).

    python benchmarks/holdout/realparts/explore.py PART.step [FaceN ...]
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[3]))
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepBndLib import BRepBndLib
from OCP.Bnd import Bnd_Box
from OCP.GeomAbs import GeomAbs_Cylinder, GeomAbs_Cone
from OCP.TopAbs import TopAbs_EDGE
from OCP.TopExp import TopExp_Explorer

from ffc_cad.cad.reader import load_part, surface_type


def main():
    part = load_part(sys.argv[1])
    want = {int(a.replace("Face", "")) for a in sys.argv[2:]}
    from ffc_cad.cad.occt import IndexedMapOfShape as M
    from OCP.TopExp import TopExp
    emap = M()
    edges = {}
    for i, f in enumerate(part.faces, 1):
        fm = M()
        TopExp.MapShapes_s(f, TopAbs_EDGE, fm)
        for k in range(1, fm.Extent() + 1):
            e = fm.FindKey(k)
            j = emap.FindIndex(e)
            if j == 0:
                j = emap.Add(e)
            edges.setdefault(j, set()).add(i)
    nb = {i: set() for i in range(1, part.n_faces + 1)}
    for s in edges.values():
        for i in s:
            nb[i] |= s - {i}
    for i, f in enumerate(part.faces, 1):
        if want and i not in want:
            continue
        s = BRepAdaptor_Surface(f)
        extra = ""
        if s.GetType() == GeomAbs_Cylinder:
            c = s.Cylinder()
            d = c.Axis().Direction()
            extra = f"R={c.Radius():.2f} ax=({d.X():.2f},{d.Y():.2f},{d.Z():.2f})"
        elif s.GetType() == GeomAbs_Cone:
            c = s.Cone()
            extra = f"R={c.RefRadius():.2f} half={c.SemiAngle()*57.3:.1f}deg"
        b = Bnd_Box()
        BRepBndLib.Add_s(f, b)
        lo, hi = b.CornerMin(), b.CornerMax()
        from OCP.GProp import GProp_GProps
        from OCP.BRepGProp import BRepGProp
        g = GProp_GProps(); BRepGProp.SurfaceProperties_s(f, g)
        print(f"Face{i:<4d} A={g.Mass():<9.1f} {surface_type(f):9s} {extra:32s} bb=({lo.X():.1f},{lo.Y():.1f},{lo.Z():.1f})-({hi.X():.1f},{hi.Y():.1f},{hi.Z():.1f}) nb={sorted(nb[i])}")


main()
