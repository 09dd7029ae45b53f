"""The class-colour legend: a dock widget listing each class, its colour and its labelled faces."""

from __future__ import annotations

from ffc_workbench import labels as L

DOCK_NAME = "FFCLegend"


def legend_rows(doc) -> tuple[list[tuple[str, tuple[float, float, float], int]], int]:
    """``([(class, rgb, n faces with a valid label)], n stale labels)`` for a document (or None).

    The paper's three classes are always listed; other classes follow in name order."""
    counts: dict[str, int] = {}
    stale = 0
    if doc is not None:
        for obj in doc.Objects:
            if hasattr(obj, "Shape") and L.has_labels(obj):
                chk = L.check_labels(obj)
                stale += len(chk.stale)
                for lab, c in L.label_counts(chk.valid).items():
                    counts[lab] = counts.get(lab, 0) + c
    names = list(L.CLASS_COLOURS) + sorted(k for k in counts if k not in L.CLASS_COLOURS)
    return [(n, L.colour_for(n), counts.get(n, 0)) for n in names], stale


def legend_html(doc) -> str:
    rows, stale = legend_rows(doc)
    parts = ["<table cellspacing='4'>"]
    for name, (r, g, b), n in rows:
        hexc = "#%02x%02x%02x" % (round(r * 255), round(g * 255), round(b * 255))
        parts.append(f"<tr><td style='background:{hexc}' width='28'>&nbsp;</td>"
                     f"<td><b>{name}</b></td><td align='right'>{n} face{'s' if n != 1 else ''}</td></tr>")
    parts.append("</table>")
    if stale:
        parts.append(f"<p style='color:#a00'>{stale} stored label(s) not applied: their faces changed "
                     "(see the report view).</p>")
    return "".join(parts)


def show() -> object:
    """Create or refresh the legend dock in FreeCAD's main window; returns the dock widget."""
    import FreeCADGui
    from PySide import QtCore, QtGui

    mw = FreeCADGui.getMainWindow()
    dock = mw.findChild(QtGui.QDockWidget, DOCK_NAME)
    if dock is None:
        dock = QtGui.QDockWidget("FFC classes", mw)
        dock.setObjectName(DOCK_NAME)
        w = QtGui.QWidget(dock)
        lay = QtGui.QVBoxLayout(w)
        lab = QtGui.QLabel(w)
        lab.setObjectName("FFCLegendText")
        lab.setTextFormat(QtCore.Qt.RichText)
        lab.setWordWrap(True)
        lay.addWidget(lab)
        btn = QtGui.QPushButton("Refresh", w)
        btn.clicked.connect(lambda: refresh())
        lay.addWidget(btn)
        lay.addStretch(1)
        dock.setWidget(w)
        mw.addDockWidget(QtCore.Qt.RightDockWidgetArea, dock)
    refresh(dock)
    dock.show()
    dock.raise_()
    return dock


def refresh(dock=None) -> None:
    import FreeCAD
    import FreeCADGui
    from PySide import QtGui

    if dock is None:
        dock = FreeCADGui.getMainWindow().findChild(QtGui.QDockWidget, DOCK_NAME)
    if dock is None:
        return
    lab = dock.findChild(QtGui.QLabel, "FFCLegendText")
    if lab is not None:
        lab.setText(legend_html(FreeCAD.ActiveDocument))
