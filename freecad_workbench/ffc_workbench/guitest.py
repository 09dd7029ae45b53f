"""Helpers of the GUI test macros (``freecad_workbench/tests/gui_*_macro.py``), run inside FreeCAD."""

from __future__ import annotations

import time


class Checks:
    """Named checks collected into ``result`` (written by the macro as result.json); the first failing
    one raises AssertionError."""

    def __init__(self) -> None:
        self.result: dict = {"checks": [], "ok": False}

    def __call__(self, cond, what: str) -> None:
        self.result["checks"].append({"check": what, "ok": bool(cond)})
        if not cond:
            raise AssertionError(what)


def pump(seconds: float = 0.5) -> None:
    """Let Qt process events for ``seconds`` (redraws, queued signals)."""
    from PySide import QtGui

    end = time.monotonic() + seconds
    while time.monotonic() < end:
        QtGui.QApplication.processEvents()
        time.sleep(0.02)
