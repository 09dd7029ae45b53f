"""The workbench's "FE mesh with rules" in a real FreeCAD GUI under Xvfb: labels on a part, the real
``ffc mesh`` through QProcess, the mesh loaded with ``Fem.read`` as a FEM mesh object over the part.
Skips like the other workbench tests (no FreeCAD, no xvfb-run, no ``.venv/bin/ffc``)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

from test_freecad_workbench import FFC, FREECAD, FREECADCMD, WB, fc_env  # noqa: F401 - fc_env is a fixture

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
    fc_env.update(FFC_EXECUTABLE=str(FFC), QTWEBENGINE_DISABLE_SANDBOX="1", FFC_GUI_OUT=str(out),
                  FFC_SCREENSHOT=str(shots / "femesh.png"))
    fc_env.pop("QT_QPA_PLATFORM", None)
    cmd = ["xvfb-run", "-a", "-s", "-screen 0 1600x1200x24", str(FREECAD), str(WB / "tests" / "gui_femesh_macro.py")]
    proc = subprocess.run(cmd, env=fc_env, capture_output=True, text=True, timeout=900)
    result_file = out / "result.json"
    result = json.loads(result_file.read_text()) if result_file.exists() else {}
    log = (proc.stdout + proc.stderr)[-4000:]
    assert proc.returncode == 0 and result.get("ok"), f"rc={proc.returncode} result={result}\n{log}"
    assert not [c for c in result["checks"] if not c["ok"]]
    assert result["rim_nodes"] == 24
    assert (shots / "femesh.png").stat().st_size > 0
