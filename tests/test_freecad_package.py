"""freecad_workbench/package.xml as FreeCAD 0.20.2 itself reads and validates it (Addon Manager).

Runs freecad_workbench/tests/validate_package_xml.py in a real freecadcmd: ``App.Metadata`` parses the
file and the Addon Manager's developer-mode ``validate_package_xml`` must log no error for it.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
WB = REPO / "freecad_workbench"
FREECADCMD = Path("/usr/bin/freecadcmd")
SCRIPT = WB / "tests" / "validate_package_xml.py"

pytestmark = [
    pytest.mark.freecad,
    pytest.mark.skipif(not FREECADCMD.exists(), reason="FreeCAD is not installed (/usr/bin/freecadcmd absent)"),
]


def _validate(package_xml: Path, tmp_path: Path) -> dict:
    result = tmp_path / "result.json"
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON") and k != "VIRTUAL_ENV"}
    env.update(FREECAD_USER_HOME=str(tmp_path / "fchome"), FFC_PACKAGE_XML=str(package_xml),
               FFC_RESULT=str(result))
    (tmp_path / "fchome").mkdir()
    code = f"p = {str(SCRIPT)!r}; exec(compile(open(p).read(), p, 'exec'))"
    proc = subprocess.run([str(FREECADCMD), "-c", code], env=env, capture_output=True, text=True, timeout=180)
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-4000:]
    return json.loads(result.read_text())


@pytest.fixture(scope="module")
def checked(tmp_path_factory) -> dict:
    return _validate(WB / "package.xml", tmp_path_factory.mktemp("pkg"))


def test_addon_manager_validator_finds_no_error(checked):
    assert checked["freecad_version"].startswith("0.20")
    assert checked["readme_requested"], "the validator did not reach the readme check"
    assert not [ln for ln in checked["validator_log"] if "Errors found" in ln or ln.lstrip().startswith("*")], \
        checked["validator_log"]


def test_freecadmin_matches_the_tested_freecad(checked):
    assert checked["freecadmin"] == checked["workbench"]["freecadmin"] == "0.20.2"
    assert checked["first_supported"] == "0.20.2"
    assert checked["supports_current"] and checked["version_ok"]
    assert checked["freecad_version"] == "0.20.2"  # the version the tests run: freecadmin says what is tested


def test_icon_licence_and_dependencies(checked):
    assert (WB / checked["icon"]).is_file() and (WB / checked["workbench"]["icon"]).is_file()
    assert checked["licenses"] == [{"name": "MIT", "file": "LICENSE"}]
    assert "MIT License" in (WB / "LICENSE").read_text()
    assert checked["workbench"]["classname"] == "FFCWorkbench"
    assert checked["internal_workbenches"] == ["Part"]
    assert checked["python_required"] == [] and checked["external_addons"] == []  # nothing pip-installed


def test_validator_reports_a_broken_package_xml(tmp_path):
    """The same check does catch errors: a file without maintainer e-mail, licence and classname."""
    text = (WB / "package.xml").read_text()
    text = text.replace('email="ffc-cad@example.org"', 'email=""').replace('<license file="LICENSE">MIT</license>', "")
    text = text.replace("<classname>FFCWorkbench</classname>", "")
    bad = tmp_path / "package.xml"
    bad.write_text(text)
    log = "".join(_validate(bad, tmp_path)["validator_log"])
    assert "No email address specified" in log
    assert "No top-level <license> found" in log
    assert "No <classname> specified for workbench" in log
