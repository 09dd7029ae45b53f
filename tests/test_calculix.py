"""CalculiX solves the volume mesh ``ffc mesh --volume`` writes: steel, the bracket's plate bottom
fixed, 1 kN on the boss's node set, one static step. Skips when ``ccx`` is not installed."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import meshio
import numpy as np
import pytest

SAMPLES = Path(__file__).resolve().parents[1] / "samples"
CCX = shutil.which("ccx")
pytestmark = pytest.mark.skipif(CCX is None, reason="CalculiX (ccx) is not installed: apt-get install calculix-ccx")


def _nset(text: str, name: str) -> np.ndarray:
    m = re.search(rf"^\*NSET, NSET={name}\n([\d,\s]+?)(?=^\*|\Z)", text, flags=re.M)
    assert m, name
    return np.array(m.group(1).replace(",", " ").split(), dtype=np.int64)


def _lines(ids: np.ndarray) -> str:
    return "\n".join(", ".join(map(str, ids[i:i + 16])) for i in range(0, len(ids), 16))


def test_ccx_solves_the_sample_volume_mesh(tmp_path: Path) -> None:
    mesh = tmp_path / "bracket.inp"
    res = subprocess.run([sys.executable, "-m", "ffc_cad", "mesh", str(SAMPLES / "bracket.step"), "--labels",
                          str(SAMPLES / "bracket.features.json"), "--out", str(mesh), "--volume", "--size", "4"],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    text = mesh.read_text()
    assert "TYPE=C3D4" in text
    points = meshio.read(mesh).points
    # the plate's bottom face (Face22, plane z = -10 of the sample) is fixed
    fixed = np.flatnonzero(np.abs(points[:, 2] + 10.0) < 1e-6) + 1
    boss = _nset(text, "BOSS_1")
    boss = boss[~np.isin(boss, fixed)]  # the boss's hole runs through the plate: its bottom rim stays fixed
    assert len(fixed) > 50 and len(boss) > 50
    load = -1000.0 / len(boss)
    deck = (f"*INCLUDE, INPUT={mesh.name}\n*NSET, NSET=FIXED\n{_lines(fixed)}\n"
            "*MATERIAL, NAME=STEEL\n*ELASTIC\n210000., 0.3\n*DENSITY\n7.85e-9\n"
            "*SOLID SECTION, ELSET=PART, MATERIAL=STEEL\n*BOUNDARY\nFIXED, 1, 3\n*STEP\n*STATIC\n*CLOAD\n"
            + "".join(f"{n}, 3, {load:.9g}\n" for n in boss)
            + "*NODE PRINT, NSET=NALL\nU\n*END STEP\n")
    (tmp_path / "job.inp").write_text(deck)
    run = subprocess.run([CCX, "-i", "job"], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0 and "ERROR" not in run.stdout, run.stdout[-2000:]
    dat = (tmp_path / "job.dat").read_text()
    rows = [ln.split() for ln in dat.splitlines() if re.match(r"^\s+\d+\s+[-\d.]+E[-+]\d+", ln)]
    u = np.array([[float(x) for x in r[1:4]] for r in rows])
    nodes = np.array([int(r[0]) for r in rows])
    assert len(u) == len(points)
    assert np.isfinite(u).all()
    mag = np.linalg.norm(u, axis=1)
    assert mag.max() > 1e-6  # the load moves the part
    assert np.abs(u[np.isin(nodes, fixed)]).max() == 0.0  # the fixed face does not move
    assert u[np.isin(nodes, boss), 2].mean() < 0  # the boss goes the way it is pushed
