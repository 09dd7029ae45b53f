"""Selected faces -> features: connected sets of faces (two faces are connected when they share an edge)."""

from __future__ import annotations

import re

_FACE_RE = re.compile(r"^Face([1-9][0-9]*)$")


def face_number(sub_name: str) -> int | None:
    """``"Face7"`` -> 7; anything else (edges, vertices, ``"Body.Pad.Face3"`` paths keep the tail)."""
    tail = str(sub_name).split(".")[-1]
    m = _FACE_RE.match(tail)
    return int(m.group(1)) if m else None


def connected_groups(shape, face_numbers) -> list[list[int]]:
    """Split face numbers (1-based, into ``shape.Faces``) into edge-connected groups.

    Groups come sorted by their smallest face number, faces inside a group ascending.
    """
    nums = sorted({int(n) for n in face_numbers})
    faces = shape.Faces
    for n in nums:
        if not 1 <= n <= len(faces):
            raise ValueError(f"no Face{n}: the shape has {len(faces)} faces")
    edges = {n: faces[n - 1].Edges for n in nums}
    parent = {n: n for n in nums}

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    def share_edge(a: int, b: int) -> bool:
        for ea in edges[a]:
            for eb in edges[b]:
                if ea.isSame(eb):
                    return True
        return False

    for i, a in enumerate(nums):
        for b in nums[i + 1:]:
            if find(a) != find(b) and share_edge(a, b):
                parent[find(b)] = find(a)
    groups: dict[int, list[int]] = {}
    for n in nums:
        groups.setdefault(find(n), []).append(n)
    return sorted((sorted(g) for g in groups.values()), key=lambda g: g[0])


def selected_faces(selection_ex) -> list[tuple[object, list[int]]]:
    """From ``Gui.Selection.getSelectionEx()``: ``[(object, [face numbers])]`` for objects with a
    shape and at least one selected face, in selection order."""
    out: dict[str, tuple[object, list[int]]] = {}
    for sel in selection_ex:
        obj = sel.Object
        if not hasattr(obj, "Shape"):
            continue
        nums = [n for n in (face_number(s) for s in sel.SubElementNames) if n is not None]
        if not nums:
            continue
        entry = out.setdefault(obj.Name, (obj, []))
        entry[1].extend(n for n in nums if n not in entry[1])
    return list(out.values())
