"""The FreeCAD workbench (freecad_workbench/), tested inside a real FreeCAD, run as subprocesses.

* ``freecadcmd -t TestFFCLogic``: labels, colours, connected face groups, renumbering guard, training
  export, CLI failure handling (no ffc needed);
* ``freecadcmd -t TestFFCCli``: FaceN parity with ``ffc faces``, classify, labelled STEP, against the
  real ``.venv/bin/ffc``;
* the GUI under Xvfb: ``FFC_ClassifySelection`` on selected faces, labels, colours, screenshot.

Each run gets its own FREECAD_USER_HOME with a ``Mod/FFC`` symlink to the workbench (isolation).
Skipped when /usr/bin/freecadcmd is absent; the CLI tests skip when .venv/bin/ffc is missing.
Set FFC_SCREENSHOT_DIR to keep the GUI screenshots (view.png, window.png) there.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
WB = REPO / "freecad_workbench"
FREECADCMD = Path("/usr/bin/freecadcmd")
FREECAD = Path("/usr/bin/freecad")
FFC = REPO / ".venv" / "bin" / "ffc"

pytestmark = [
    pytest.mark.freecad,
    pytest.mark.skipif(not FREECADCMD.exists(), reason="FreeCAD is not installed (/usr/bin/freecadcmd absent)"),
]

needs_cli = pytest.mark.skipif(not FFC.exists(), reason=f"the ffc CLI is not installed ({FFC} is missing)")


@pytest.fixture(scope="session")
def cli_model(tmp_path_factory) -> str | None:
    """None when ffc's bundled model loads (``ffc model`` exits 0); else a model trained here with the
    real ``ffc train`` on the project's samples/ (so the workbench tests do not depend on it)."""
    if not FFC.exists():
        pytest.skip(f"the ffc CLI is not installed ({FFC} is missing)")
    probe = subprocess.run([str(FFC), "model"], capture_output=True, text=True, timeout=120)
    if probe.returncode == 0:
        return None
    samples = REPO / "samples"
    if not any(samples.glob("*.features.json")):
        pytest.fail(f"ffc's bundled model does not load ({probe.stderr.strip()}) and samples/ is empty")
    out = tmp_path_factory.mktemp("model") / "samples-model.npz"
    proc = subprocess.run([str(FFC), "train", str(samples), "--out", str(out), "--workers", "1"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    print(f"bundled model unavailable ({probe.stderr.strip()}); using {out} trained on samples/")
    return str(out)


@pytest.fixture()
def fc_env(tmp_path: Path) -> dict[str, str]:
    home = tmp_path / "fchome"
    (home / "Mod").mkdir(parents=True)
    (home / "Mod" / "FFC").symlink_to(WB, target_is_directory=True)
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON") and k != "VIRTUAL_ENV"}
    env.update(FREECAD_USER_HOME=str(home), FFC_TEST_TMP=str(tmp_path / "work"), FFC_NO_DIALOGS="1")
    env.pop("FFC_EXECUTABLE", None)
    env.pop("FFC_MODEL", None)
    (tmp_path / "work").mkdir()
    return env


def _run_fc_tests(module: str, env: dict[str, str], timeout: float) -> str:
    proc = subprocess.run([str(FREECADCMD), "-t", module], env=env, capture_output=True, text=True,
                          timeout=timeout, cwd=env["FFC_TEST_TMP"])
    out = proc.stdout + proc.stderr
    summary = [ln for ln in out.splitlines() if ln.startswith(("Ran ", "OK", "FAILED"))]
    assert proc.returncode == 0, f"freecadcmd -t {module} rc={proc.returncode}\n{out[-6000:]}"
    assert any(ln.startswith("OK") for ln in summary), out[-3000:]
    return "\n".join(summary)


def test_package_metadata():
    root = ET.parse(WB / "package.xml").getroot()
    ns = {"p": "https://wiki.freecad.org/Package_Metadata"}
    assert root.find("p:name", ns).text == "FFC"
    assert root.find("p:freecadmin", ns).text.startswith("0.20")
    wb = root.find("p:content/p:workbench", ns)
    assert wb.find("p:classname", ns).text == "FFCWorkbench"
    assert (WB / root.find("p:icon", ns).text).is_file()
    for cmd in ("ClassifySelection", "LabelBoss", "LabelRib", "LabelOther", "ExportTrainingSet", "Train",
                "ChooseModel", "ExportLabeledStep", "ClearLabels", "ShowLegend", "FindFeatures",
                "NextFoundFeature", "SetFoundFeature", "ClassifyFound"):
        svg = WB / "Resources" / "icons" / f"FFC_{cmd}.svg"
        assert svg.is_file() and ET.parse(svg).getroot().tag.endswith("svg")


def test_install_script(tmp_path: Path):
    env = dict(os.environ, FREECAD_USER_HOME=str(tmp_path / "h"))
    subprocess.run(["sh", str(WB / "install.sh")], env=env, check=True, capture_output=True, timeout=30)
    link = tmp_path / "h" / "Mod" / "FFC"
    assert link.is_symlink() and link.resolve() == WB.resolve()
    subprocess.run(["sh", str(WB / "install.sh"), "--uninstall"], env=env, check=True, capture_output=True,
                   timeout=30)
    assert not link.exists()


def test_freecad_logic(fc_env):
    print(_run_fc_tests("TestFFCLogic", fc_env, timeout=180))


@needs_cli
def test_freecad_cli(fc_env, cli_model):
    fc_env.update(FFC_EXECUTABLE=str(FFC), FFC_TEST_TRAIN="1")
    if cli_model:
        fc_env["FFC_MODEL"] = cli_model
    summary = _run_fc_tests("TestFFCCli", fc_env, timeout=900)
    print(summary)


def _run_gui_macro(fc_env: dict[str, str], cli_model: str | None, out: Path, macro: str,
                   env: dict[str, str]) -> dict:
    """Run a GUI macro of freecad_workbench/tests in FreeCAD under Xvfb; returns its checked result.json."""
    fc_env.update(FFC_EXECUTABLE=str(FFC), QTWEBENGINE_DISABLE_SANDBOX="1", FFC_GUI_OUT=str(out), **env)
    fc_env.pop("QT_QPA_PLATFORM", None)  # offscreen crashes saveImage
    if cli_model:
        fc_env["FFC_MODEL"] = cli_model
    cmd = ["xvfb-run", "-a", "-s", "-screen 0 1600x1200x24", str(FREECAD), str(WB / "tests" / macro)]
    proc = subprocess.run(cmd, env=fc_env, capture_output=True, text=True, timeout=900)
    result_file = out / "result.json"
    result = json.loads(result_file.read_text()) if result_file.exists() else {}
    log = (proc.stdout + proc.stderr)[-4000:]
    assert proc.returncode == 0 and result.get("ok"), f"rc={proc.returncode} result={result}\n{log}"
    assert not [c for c in result["checks"] if not c["ok"]]
    return result


needs_gui = pytest.mark.skipif(not FREECAD.exists() or shutil.which("xvfb-run") is None,
                               reason="needs /usr/bin/freecad and xvfb-run")


@needs_cli
@needs_gui
def test_freecad_gui_classify(fc_env, cli_model, tmp_path: Path):
    out = tmp_path / "gui"
    shots = Path(os.environ.get("FFC_SCREENSHOT_DIR") or out)
    shots.mkdir(parents=True, exist_ok=True)
    result = _run_gui_macro(fc_env, cli_model, out, "gui_classify_macro.py",
                            {"FFC_SCREENSHOT": str(shots / "view.png"),
                             "FFC_SCREENSHOT_WINDOW": str(shots / "window.png")})
    assert (shots / "view.png").stat().st_size > 0
    print(f"GUI classify took {result.get('classify_s')} s; labels {result.get('FFCLabels')}")


@needs_cli
@needs_gui
def test_freecad_gui_find_features(fc_env, cli_model, tmp_path: Path):
    """FFC_FindFeatures in the real GUI: ffc extract via QProcess, one neutral colour per proposed
    feature, outlines, feature-by-feature selection, a group fixed from the selection, then
    FFC_ClassifyFound; one undo step per command (gui_find_features_macro.py)."""
    out = tmp_path / "gui-find"
    shots = Path(os.environ.get("FFC_SCREENSHOT_DIR") or out)
    shots.mkdir(parents=True, exist_ok=True)
    result = _run_gui_macro(fc_env, cli_model, out, "gui_find_features_macro.py",
                            {"FFC_SCREENSHOT": str(shots / "find-features.png")})
    assert len(result["checks"]) >= 12 and (shots / "find-features.png").stat().st_size > 0
