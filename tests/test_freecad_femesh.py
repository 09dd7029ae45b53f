"""The workbench's "FE mesh with rules" in a real FreeCAD GUI under Xvfb: labels on a part, the real
``ffc mesh`` through QProcess, the mesh loaded with ``Fem.read`` as a FEM mesh object over the part.
Skips like the other workbench tests (no FreeCAD, no xvfb-run, no ``.venv/bin/ffc``)."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from test_freecad_workbench import FFC, FREECAD, FREECADCMD, _run_gui_macro, fc_env  # noqa: F401 - fc_env is a fixture

pytestmark = [
    pytest.mark.freecad,
    pytest.mark.skipif(not FREECADCMD.exists() or not FREECAD.exists() or shutil.which("xvfb-run") is None,
                       reason="needs Debian's freecad and xvfb-run"),
    pytest.mark.skipif(not FFC.exists(), reason=f"the ffc CLI is not installed ({FFC} is missing)"),
]


def test_freecad_gui_fe_mesh_with_rules(fc_env, tmp_path: Path):  # noqa: F811 - the fixture
    out = tmp_path / "gui"
    shots = Path(os.environ.get("FFC_SCREENSHOT_DIR") or out)
    shots.mkdir(parents=True, exist_ok=True)
    result = _run_gui_macro(fc_env, None, out, "gui_femesh_macro.py", {"FFC_SCREENSHOT": str(shots / "femesh.png")})
    assert result["rim_nodes"] == 24
    assert (shots / "femesh.png").stat().st_size > 0
