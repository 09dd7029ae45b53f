#!/usr/bin/env python
"""Renders of the real-part development set and its contact sheet.

Each map ``<stem>.features.json`` in this folder is drawn in three views with every feature's faces
coloured by label (boss red/orange, rib blue, other green, base grey) and face boundaries drawn thin,
to ``renders/<stem>.png``; then all renders are tiled into ``contact_sheet.png``.

    PYTHONPATH=. .venv/bin/python benchmarks/realparts/render_all.py            # every map, then the sheet
    PYTHONPATH=. .venv/bin/python benchmarks/realparts/render_all.py STEM ...   # these maps, then the sheet
    PYTHONPATH=. .venv/bin/python benchmarks/realparts/render_all.py --sheet    # the sheet only
    PYTHONPATH=. .venv/bin/python benchmarks/realparts/render_all.py --table    # counts per class (README table)

Needs ``../shared`` (the STEP files in ``../shared/realparts`` and the software z-buffer renderer
``../shared/tools/render_features.py``); the extra parts in ``extra/`` are in the repository. Faces are numbered as ffc_cad numbers them
(:func:`ffc_cad.cad.reader.map_faces`), not as the shared tool does, so multi-solid files come out right.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
TOOLS = REPO.parent / "shared" / "tools"

#: views (azimuth, elevation in degrees) per part where the default ones hide features
VIEWS: dict[str, tuple[tuple[float, float], ...]] = {
    "AS__nist_ctc_04": ((-60.0, -45.0), (30.0, -60.0), (-60.0, 40.0)),
    "OCCT__bug33398_valve": ((-60.0, 32.0), (120.0, -30.0), (-150.0, 20.0)),
    "AS__0051_flipping_joystick_assembly": ((-60.0, 32.0), (90.0, 10.0), (-60.0, -40.0), (120.0, -40.0)),
    "OCCT__occ_Top": ((120.0, 32.0), (120.0, -40.0), (-150.0, 60.0)),
    "OCCT__occ_CrankArm": ((-60.0, 32.0), (120.0, 32.0), (-60.0, -40.0)),
    "OCCT__occ_Bottom": ((-60.0, 32.0), (-90.0, 10.0), (-150.0, 20.0), (-60.0, -40.0)),
}
DEFAULT_VIEWS = ((-60.0, 32.0), (120.0, 32.0), (-60.0, -40.0))


def _renderer():
    if not (TOOLS / "render_features.py").is_file():
        sys.exit(f"error: {TOOLS / 'render_features.py'}: not found (the renderer lives in ../shared/tools)")
    sys.path.insert(0, str(TOOLS))
    import render_features  # noqa: PLC0415 - lives outside the repository

    render_features.quiet()
    return render_features


def load_shape_faces(path: Path):
    """The root shape and its faces in FaceN order; a file with no solid (a surface model) is still read."""
    from ffc_cad.cad.reader import _read_step, load_part, map_faces  # noqa: PLC0415
    from ffc_cad.errors import InputError  # noqa: PLC0415

    try:
        part = load_part(path)
        return part.shape, part.faces
    except InputError:  # surface models: the renderer needs no solid
        shape = _read_step(path)
        return shape, map_faces(shape)


def tessellate(shape, faces):
    """Triangles of every face, in FaceN order.

    Returns:
        V : (n, 3) float vertices; T : (m, 3) int triangles; FID : (m,) int FaceN of each triangle;
        E : list of (k, 3) float edge polylines.
    """
    from OCP.BRep import BRep_Tool  # noqa: PLC0415
    from OCP.BRepAdaptor import BRepAdaptor_Curve  # noqa: PLC0415
    from OCP.BRepBndLib import BRepBndLib  # noqa: PLC0415
    from OCP.BRepMesh import BRepMesh_IncrementalMesh  # noqa: PLC0415
    from OCP.BRepTools import BRepTools  # noqa: PLC0415
    from OCP.Bnd import Bnd_Box  # noqa: PLC0415
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_REVERSED  # noqa: PLC0415
    from OCP.TopExp import TopExp  # noqa: PLC0415
    from OCP.TopLoc import TopLoc_Location  # noqa: PLC0415
    from ffc_cad.cad.occt import IndexedMapOfShape as ShapeMap  # noqa: PLC0415
    from ffc_cad.cad.occt import as_edge  # noqa: PLC0415

    bb = Bnd_Box()
    BRepBndLib.Add_s(shape, bb, False)
    p, q = bb.CornerMin(), bb.CornerMax()
    diag = math.dist((p.X(), p.Y(), p.Z()), (q.X(), q.Y(), q.Z()))
    BRepTools.Clean_s(shape)
    BRepMesh_IncrementalMesh(shape, 0.0015 * diag, False, 0.25, False)
    V, T, FID, off = [], [], [], 0
    for number, face in enumerate(faces, start=1):
        loc = TopLoc_Location()
        tri = BRep_Tool.Triangulation_s(face, loc)
        if tri is None:
            continue
        tr = loc.Transformation()
        pts = [tri.Node(j).Transformed(tr) for j in range(1, tri.NbNodes() + 1)]
        P = np.array([[n.X(), n.Y(), n.Z()] for n in pts])
        F = np.array([[tri.Triangle(j).Value(k) for k in (1, 2, 3)] for j in range(1, tri.NbTriangles() + 1)]) - 1
        if face.Orientation() == TopAbs_REVERSED:
            F = F[:, [0, 2, 1]]
        V.append(P)
        T.append(F + off)
        FID.append(np.full(len(F), number))
        off += len(P)
    em = ShapeMap()
    TopExp.MapShapes_s(shape, TopAbs_EDGE, em)
    E = []
    for i in range(1, em.Extent() + 1):
        e = as_edge(em.FindKey(i))
        if BRep_Tool.Degenerated_s(e):
            continue
        c = BRepAdaptor_Curve(e)
        t = np.linspace(c.FirstParameter(), c.LastParameter(), 40)
        E.append(np.array([[c.Value(x).X(), c.Value(x).Y(), c.Value(x).Z()] for x in t]))
    return np.vstack(V), np.vstack(T), np.concatenate(FID), E


def render_map(map_path: Path, out_png: Path, views=None, focus: list[int] | None = None,
               margin: float = 0.6, size: tuple[int, int] = (640, 520)) -> Path:
    """Draw one feature map.

    Args:
        map_path: an ``ffc-features/1`` file.
        out_png: where to write the PNG.
        views: (azimuth, elevation) pairs; default ``VIEWS[stem]`` or ``DEFAULT_VIEWS``.
        focus: FaceN numbers to zoom on (geometry farther than ``margin`` x their extent is dropped).
        margin: see ``focus``.
        size: pixels (width, height) of each view.

    Returns:
        out_png.
    """
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    from ffc_cad.featuremap import load_feature_map  # noqa: PLC0415

    rf = _renderer()
    fmap = load_feature_map(map_path)
    stem = map_path.name.removesuffix(".features.json")
    shape, faces = load_shape_faces(fmap.part_path())
    V, T, FID, E = tessellate(shape, faces)
    colour = {}
    legend = []
    count: dict[str, int] = {}
    for feat in fmap.features:
        k = count.get(feat.label, 0)
        count[feat.label] = k + 1
        pal = rf.PALETTE.get(feat.label, rf.PALETTE[None])
        col = pal[k % len(pal)]
        legend.append((f"{feat.id} ({len(feat.faces)})", col))
        for n in feat.faces:
            colour[n] = col
    face_col = np.array([colour.get(i, rf.BASE) for i in range(len(faces) + 1)], float)
    if focus:
        sel = np.isin(FID, focus)
        pts = V[np.unique(T[sel])]
        lo, hi = pts.min(0), pts.max(0)
        pad = margin * max(np.linalg.norm(hi - lo), 1.0)
        inside = np.all((V > lo - pad) & (V < hi + pad), axis=1)
        keep = inside[T].all(axis=1)
        T, FID = T[keep], FID[keep]
        used, T = np.unique(T, return_inverse=True)
        V, T = V[used], T.reshape(-1, 3)
        E = [e for e in E if np.all((e > lo - pad) & (e < hi + pad), axis=1).any()]
    views = views or VIEWS.get(stem, DEFAULT_VIEWS)
    imgs = [rf.render_view(V, T, face_col[FID], E, a, e, W=size[0], H=size[1]) for a, e in views]
    fig, axs = plt.subplots(1, len(imgs), figsize=(size[0] / 100 * len(imgs), size[1] / 100 + 0.9), dpi=100)
    for ax, im, (a, e) in zip(np.atleast_1d(axs), imgs, views):
        ax.imshow(im)
        ax.set_axis_off()
        ax.set_title(f"azim {a:g} elev {e:g}", fontsize=8)
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for _, c in legend]
    if handles:
        fig.legend(handles, [n for n, _ in legend], loc="lower center", ncol=min(8, len(handles)),
                   fontsize=7, frameon=False)
    per = ", ".join(f"{v} {k}" for k, v in sorted(count.items()))
    fig.suptitle(f"{stem}  ({len(faces)} faces; {per})", fontsize=10)
    nrows = math.ceil(len(handles) / 8)
    fig.tight_layout(rect=(0, 0.03 + 0.035 * nrows, 1, 0.95))
    out_png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_png)
    plt.close(fig)
    _shrink(out_png)
    return out_png


def _shrink(png: Path, colours: int = 96) -> None:
    """Re-save ``png`` with a palette of ``colours`` (renders are flat-shaded: a few colours suffice)."""
    from PIL import Image  # noqa: PLC0415 - comes with matplotlib

    with Image.open(png) as im:
        small = im.convert("RGB").quantize(colors=colours, method=Image.Quantize.MEDIANCUT)
    small.save(png, optimize=True)


def contact_sheet(pngs: list[Path], out_png: Path, columns: int = 2) -> Path:
    """Tile the renders (downscaled) into one image."""
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    rows = math.ceil(len(pngs) / columns)
    fig, axs = plt.subplots(rows, columns, figsize=(9 * columns, 2.9 * rows), dpi=80)
    for ax in np.atleast_1d(axs).ravel():
        ax.set_axis_off()
    for ax, p in zip(np.atleast_1d(axs).ravel(), pngs):
        ax.imshow(plt.imread(p))
    fig.tight_layout(pad=0.2)
    fig.savefig(out_png)
    plt.close(fig)
    _shrink(out_png, 128)
    return out_png


def count_table(maps: list[Path]) -> str:
    """Markdown table: features per class per part, and the totals."""
    from ffc_cad.featuremap import load_feature_map  # noqa: PLC0415

    classes = ("boss", "rib", "other")
    rows = ["| part | " + " | ".join(classes) + " | features | faces |", "|---" * (len(classes) + 3) + "|"]
    total = dict.fromkeys(classes, 0)
    n_faces = 0
    for m in maps:
        fmap = load_feature_map(m)
        c = {k: sum(f.label == k for f in fmap.features) for k in classes}
        faces = sum(len(f.faces) for f in fmap.features)
        for k in classes:
            total[k] += c[k]
        n_faces += faces
        rows.append(f"| {m.name.removesuffix('.features.json')} | " + " | ".join(str(c[k]) for k in classes)
                    + f" | {sum(c.values())} | {faces} |")
    rows.append(f"| **{len(maps)} parts** | " + " | ".join(f"**{total[k]}**" for k in classes)
                + f" | **{sum(total.values())}** | **{n_faces}** |")
    return "\n".join(rows)


def main(argv: list[str]) -> int:
    maps = sorted(HERE.glob("*.features.json"))
    if "--table" in argv:
        print(count_table(maps))
        return 0
    if "--sheet" not in argv:
        want = [a for a in argv if not a.startswith("-")]
        for m in maps:
            stem = m.name.removesuffix(".features.json")
            if want and stem not in want:
                continue
            print(render_map(m, HERE / "renders" / f"{stem}.png"))
    pngs = [HERE / "renders" / (m.name.removesuffix(".features.json") + ".png") for m in maps]
    print(contact_sheet([p for p in pngs if p.is_file()], HERE / "contact_sheet.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
