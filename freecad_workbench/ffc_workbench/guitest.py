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


def run_and_exit(body, out_dir: str, result: dict) -> None:
    """Run the macro's ``body()``, write ``result`` (ok, checks, error) to ``out_dir/result.json`` and
    leave FreeCAD with exit code 0 only when it passed (``os._exit``: FreeCAD's own code is always 0)."""
    import json
    import os
    import traceback

    rc = 1
    try:
        body()
        result["ok"] = True
        rc = 0
    except Exception:  # noqa: BLE001 - reported in result.json
        result["error"] = traceback.format_exc()
        traceback.print_exc()
    finally:
        try:
            with open(os.path.join(out_dir, "result.json"), "w") as fh:
                json.dump(result, fh, indent=2)
        finally:
            os._exit(rc)
