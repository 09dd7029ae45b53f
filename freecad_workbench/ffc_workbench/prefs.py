"""Workbench settings in FreeCAD's parameter tree (``User parameter:BaseApp/Preferences/Mod/FFC``)."""

from __future__ import annotations

import FreeCAD

PARAM_PATH = "User parameter:BaseApp/Preferences/Mod/FFC"


def params():
    return FreeCAD.ParamGet(PARAM_PATH)


def get_string(name: str, default: str = "") -> str:
    return params().GetString(name, default)


def set_string(name: str, value: str) -> None:
    params().SetString(name, value or "")


def get_int(name: str, default: int) -> int:
    return params().GetInt(name, default)


def executable_setting() -> str:
    """``FfcExecutable``: the ``ffc`` command chosen by the user ("" = detect)."""
    return get_string("FfcExecutable", "").strip()


def model_setting() -> str:
    """``ModelPath``: the model file in use ("" = the model bundled with ffc, no ``--model`` flag)."""
    return get_string("ModelPath", "").strip()


def set_model(path: str) -> None:
    set_string("ModelPath", path)


def timeout_s(kind: str) -> int:
    """Time limit of one CLI run: ``ClassifyTimeout`` (default 900 s), ``TrainTimeout`` (3600 s),
    ``FacesTimeout`` (120 s), ``ExtractTimeout`` (900 s)."""
    defaults = {"classify": 900, "train": 3600, "faces": 120, "extract": 900}
    return max(5, get_int(kind.capitalize() + "Timeout", defaults.get(kind, 900)))
