"""Render ``docs/femesh.png``: the rule-compliant surface mesh of ``samples/bracket.step``.

Run: ``python docs/make_femesh_picture.py``. Meshes the sample with the bundled rules
(``ffc_cad.api.mesh_part``, ``.inp``), checks it, then draws the shells coloured by feature group with
the nodes of every boss circle as dots: left the whole part, right the boss close up.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import meshio  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

from ffc_cad.api import mesh_part  # noqa: E402
from ffc_cad.classes import colour_for  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
GREY = (0.78, 0.78, 0.78)


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "bracket.inp"
        res = mesh_part(ROOT / "samples" / "bracket.step", ROOT / "samples" / "bracket.features.json", out=out,
                        check=True)
        assert res.check is not None and res.check.passed, res.check.table() if res.check else "no check"
        m = meshio.read(out)
    tri = np.concatenate([c.data for c in m.cells if c.type == "triangle"])
    colour = np.tile(GREY, (len(tri), 1))
    for name, nodes in m.point_sets.items():
        label = name.split("_")[0].lower()
        if name in ("PART", "NALL") or label not in ("boss", "rib", "other"):
            continue
        on = np.zeros(len(m.points), bool)
        on[nodes] = True
        colour[on[tri].all(axis=1)] = colour_for(label)
    rings = []  # the nodes of each boss circle, in angle order (closed)
    for t in res.targets.circles:
        p = m.points - t.centre
        h = p @ t.axis
        r = np.linalg.norm(p - np.outer(h, t.axis), axis=1)
        on = m.points[(np.abs(h) < 1e-6) & (np.abs(r - t.radius) < 1e-6)]
        q = on - t.centre
        ang = np.arctan2(q @ np.cross(t.axis, t.xdir), q @ t.xdir)
        on = on[np.argsort(ang)]
        rings.append(np.vstack([on, on[:1]]) if t.closed else on)
    boss_centre = res.targets.circles[0].centre
    fig = plt.figure(figsize=(14, 6.5), dpi=110)
    views = [("whole part: boss (red), rib (blue) with edges <= 3 mm, other (yellow)", None),
             ("boss close up, its circular edges drawn through the nodes: 24 per circle, 15 deg apart", 22.0)]
    for k, (title, half) in enumerate(views):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d", computed_zorder=False)
        keep = np.ones(len(tri), bool)
        if half is not None:  # the boss and the plate's top around it
            c = m.points[tri].mean(axis=1)
            keep = np.all(np.abs(c[:, :2] - boss_centre[:2]) < half, axis=1) & (c[:, 2] > -1e-6)
        poly = Poly3DCollection(m.points[tri[keep]], facecolors=colour[keep], edgecolors=(0.1, 0.1, 0.1),
                                linewidths=0.15 if half is None else 0.3, zorder=1)
        ax.add_collection3d(poly)
        if half is not None:  # drawn over the shells, hidden ones included (an x-ray of the rings)
            for ring in rings:
                ax.plot(ring[:, 0], ring[:, 1], ring[:, 2], "-o", color="k", ms=3.5, lw=1.0, zorder=5)
        pts = m.points[tri[keep]].reshape(-1, 3)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        mid, span = (lo + hi) / 2, (hi - lo).max() / 2
        ax.set_xlim(mid[0] - span, mid[0] + span)
        ax.set_ylim(mid[1] - span, mid[1] + span)
        ax.set_zlim(mid[2] - span, mid[2] + span)
        ax.view_init(elev=38, azim=-60)
        ax.set_axis_off()
        ax.set_title(title, fontsize=10)
    fig.suptitle(f"ffc mesh samples/bracket.step (2 mm, bundled rules): {res.n_nodes} nodes, "
                 f"{res.n_elements} S3 shells, check passed", fontsize=11)
    fig.tight_layout()
    fig.savefig(ROOT / "docs" / "femesh.png")
    print(ROOT / "docs" / "femesh.png")


if __name__ == "__main__":
    main()
