"""A paper-style figure of generated parts, feature faces coloured by label (read back from the files)."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepMesh import BRepMesh_IncrementalMesh
from OCP.TopAbs import TopAbs_REVERSED
from OCP.TopLoc import TopLoc_Location

from ffc_cad.cad.reader import load_part
from ffc_cad.extras import Extra, require
from ffc_cad.featuremap import load_feature_map
from ffc_cad.fileio import atomic_output
from ffc_cad.synth.stepio import quiet_stdout

__all__ = ["LABEL_COLOURS", "write_gallery", "face_triangles"]

LABEL_COLOURS: dict[str | None, tuple[float, float, float]] = {
    "boss": (0.85, 0.25, 0.2),
    "rib": (0.2, 0.45, 0.85),
    "other": (0.25, 0.7, 0.3),
    None: (0.72, 0.72, 0.72),
}


def _subdivide(tri: np.ndarray, max_edge: float, rounds: int = 5) -> tuple[np.ndarray, np.ndarray]:
    """Split triangles (m, 3, 3) into four until no edge is longer than ``max_edge``.

    Returns:
        (triangles, index of the original triangle each came from).
    """
    src = np.arange(len(tri))
    for _ in range(rounds):
        edges = np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2).max(axis=1)
        big = edges > max_edge
        if not big.any():
            break
        t = tri[big]
        a, b, c = t[:, 0], t[:, 1], t[:, 2]
        ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
        parts = [np.stack(x, axis=1) for x in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))]
        tri = np.concatenate([tri[~big]] + parts)
        src = np.concatenate([src[~big]] + [src[big]] * 4)
    return tri, src


def face_triangles(face, deflection: float) -> np.ndarray:  # noqa: ANN001 - an OCP TopoDS_Face
    """Triangles (m, 3, 3) of an already meshed face, in world coordinates, outward-oriented."""
    loc = TopLoc_Location()
    tri = BRep_Tool.Triangulation_s(face, loc)
    if tri is None:
        return np.zeros((0, 3, 3))
    trsf = loc.Transformation()
    pts = []
    for i in range(1, tri.NbNodes() + 1):
        p = tri.Node(i).Transformed(trsf)
        pts.append((p.X(), p.Y(), p.Z()))
    pts_a = np.array(pts)
    idx = []
    for i in range(1, tri.NbTriangles() + 1):
        a, b, c = tri.Triangle(i).Get()
        idx.append((a - 1, b - 1, c - 1))
    if not idx:
        return np.zeros((0, 3, 3))
    out = pts_a[np.array(idx)]
    if face.Orientation() == TopAbs_REVERSED:
        out = out[:, ::-1]
    return out


def write_gallery(parts: Sequence[tuple[Path, Path, str]], out_png: Path, columns: int = 3) -> Path:
    """Render parts into one PNG.

    Args:
        parts: (STEP path, feature-map path, caption) per part.
        out_png: the image to write.
        columns: panels per row.

    Returns:
        ``out_png``.
    """
    matplotlib = require("matplotlib", Extra.PLOTS, "the synth gallery")

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    n = len(parts)
    cols = min(columns, max(n, 1))
    rows = (n + cols - 1) // cols
    fig = plt.figure(figsize=(5.0 * cols, 4.6 * rows + 0.6), dpi=110)
    light = np.array([0.4, -0.5, 0.75])
    light /= np.linalg.norm(light)
    for p_i, (step, fmap_path, caption) in enumerate(parts):
        with quiet_stdout():
            part = load_part(step)
        fmap = load_feature_map(fmap_path)
        owner = {n_: f.label for f in fmap.features for n_ in f.faces}
        BRepMesh_IncrementalMesh(part.shape, 0.8, False, 0.4, False)
        tris, cols_, feat_pts = [], [], []
        for i, face in enumerate(part.faces, start=1):
            t = face_triangles(face, 0.8)
            if not len(t):
                continue
            tris.append(t)
            cols_.append(np.tile(LABEL_COLOURS[owner.get(i)], (len(t), 1)))
            if i in owner:
                feat_pts.append(t.mean(axis=1))
        tri = np.concatenate(tris)
        col = np.concatenate(cols_)
        # view: look along the part's smallest principal axis, so the features face the camera
        pts = tri.reshape(-1, 3)
        centre = pts.mean(axis=0)
        _, sv, vt = np.linalg.svd(pts - centre, full_matrices=False)
        towards = (np.concatenate(feat_pts).mean(axis=0) - centre) if feat_pts else vt[2]
        axis = vt[2] if float(towards @ vt[2]) >= 0 else -vt[2]
        if sv[2] > 0.35 * sv[1] and np.linalg.norm(towards) > 1e-6:  # bulky part: look at the features
            axis = towards / np.linalg.norm(towards)
            ref = vt[0] - (vt[0] @ axis) * axis
            vt = np.stack([ref / np.linalg.norm(ref), np.cross(axis, ref), axis])
        # rotate into (vt0, vt1, axis) coordinates and tilt for a 3/4 view
        rot = np.stack([vt[0], np.cross(axis, vt[0]), axis])
        tri_l = (tri - centre) @ rot.T
        nrm = np.cross(tri_l[:, 1] - tri_l[:, 0], tri_l[:, 2] - tri_l[:, 0])
        nrm /= np.linalg.norm(nrm, axis=1, keepdims=True) + 1e-12
        elev, azim = np.radians(38.0), np.radians(-60.0)
        eye = np.array([np.cos(elev) * np.cos(azim), np.cos(elev) * np.sin(azim), np.sin(elev)])
        keep = nrm @ eye > -1e-3  # back-face culling: the painter's sort then has little to get wrong
        tri_l, nrm, col = tri_l[keep], nrm[keep], col[keep]
        size = float(np.ptp(tri_l.reshape(-1, 3), axis=0).max())
        tri_l, src = _subdivide(tri_l, size / 35.0)
        col, nrm = col[src], nrm[src]
        shade = 0.45 + 0.55 * np.abs(nrm @ light)
        ax = fig.add_subplot(rows, cols, p_i + 1, projection="3d")
        ax.add_collection3d(Poly3DCollection(tri_l, facecolors=col * shade[:, None],
                                             edgecolors=col * shade[:, None], linewidths=0.3))
        lo, hi = tri_l.reshape(-1, 3).min(axis=0), tri_l.reshape(-1, 3).max(axis=0)
        mid, span = (lo + hi) / 2, float((hi - lo).max()) / 2
        ax.set_xlim(mid[0] - span, mid[0] + span)
        ax.set_ylim(mid[1] - span, mid[1] + span)
        ax.set_zlim(mid[2] - span, mid[2] + span)
        ax.view_init(elev=38, azim=-60)
        ax.computed_zorder = False
        ax.set_axis_off()
        counts = {lab: sum(1 for f in fmap.features if f.label == lab) for lab in ("boss", "rib", "other")}
        ax.set_title(f"{caption}\n" + ", ".join(f"{v} {k}" for k, v in counts.items()), fontsize=9)
    handles = [Patch(color=c, label=str(k) if k else "unlabelled (base)") for k, c in LABEL_COLOURS.items()]
    fig.legend(handles=handles, loc="lower center", ncol=4, frameon=False)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    with atomic_output(Path(out_png)) as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)
    return Path(out_png)
