"""Messages: always to the report view; also a message box in the GUI.

Set the environment variable ``FFC_NO_DIALOGS=1`` (the GUI tests do) to skip the boxes.
"""

from __future__ import annotations

import os

import FreeCAD


def _boxes() -> bool:
    return bool(FreeCAD.GuiUp) and not os.environ.get("FFC_NO_DIALOGS")


def _parent():
    try:
        import FreeCADGui

        return FreeCADGui.getMainWindow()
    except Exception:  # noqa: BLE001
        return None


def error(title: str, text: str) -> None:
    FreeCAD.Console.PrintError(f"FFC: {title}: {text}\n")
    if _boxes():
        from PySide import QtGui

        QtGui.QMessageBox.warning(_parent(), f"FFC - {title}", text)


def warning(title: str, text: str) -> None:
    FreeCAD.Console.PrintWarning(f"FFC: {title}: {text}\n")
    if _boxes():
        from PySide import QtGui

        QtGui.QMessageBox.warning(_parent(), f"FFC - {title}", text)


def info(title: str, text: str) -> None:
    FreeCAD.Console.PrintMessage(f"FFC: {title}: {text}\n")
    if _boxes():
        from PySide import QtGui

        QtGui.QMessageBox.information(_parent(), f"FFC - {title}", text)


def ask_folder(title: str, start: str = "") -> str:
    from PySide import QtGui

    return QtGui.QFileDialog.getExistingDirectory(_parent(), title, start) or ""


def ask_save(title: str, start: str, filt: str) -> str:
    from PySide import QtGui

    res = QtGui.QFileDialog.getSaveFileName(_parent(), title, start, filt)
    return (res[0] if isinstance(res, tuple) else res) or ""


def ask_open(title: str, start: str, filt: str) -> str:
    from PySide import QtGui

    res = QtGui.QFileDialog.getOpenFileName(_parent(), title, start, filt)
    return (res[0] if isinstance(res, tuple) else res) or ""
