"""``ffc mesh --check`` on generated parts (``ffc synth``, map labels): the rules are met on >= 20 of
them. A part that gmsh itself cannot mesh (it loops on some generated B-spline faces, with or without
rules) must fail with a one-line timeout error, and is counted apart."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from test_femesh import assert_rules_met

FFC = [sys.executable, "-m", "ffc_cad"]
N_PARTS = 24  #: generated; at least 20 must mesh
MIN_MESHED = 20


@pytest.fixture(scope="module")
def generated(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("synth")
    res = subprocess.run([*FFC, "synth", str(d), "--count", str(N_PARTS), "--seed", "7"], capture_output=True,
                         text=True, timeout=900, env={**os.environ, "FFC_WORKERS": "1"})
    assert res.returncode == 0, res.stderr
    return d


@pytest.mark.slow
def test_generated_parts_meet_the_rules(generated: Path) -> None:
    env = {**os.environ, "FFC_MESH_TIMEOUT": "20"}
    meshed, timed_out, n_circles, n_ridges = [], [], 0, 0
    for step in sorted(generated.glob("*.step")):
        out = step.with_suffix(".inp")
        res = subprocess.run([*FFC, "mesh", str(step), "--labels", str(step.with_suffix(".features.json")),
                              "--out", str(out), "--check"], capture_output=True, text=True, timeout=600, env=env)
        if res.returncode == 2 and "did not finish meshing" in res.stderr:
            assert len(res.stderr.strip().splitlines()) == 1 and not out.exists()
            timed_out.append(step.name)
            continue
        assert res.returncode == 0, (step.name, res.stderr, res.stdout)
        check = json.loads(step.with_name(step.stem + ".check.json").read_text())
        assert_rules_met(check)
        n_circles += sum(r["rule"] == "nodes_around_step_deg" for r in check["rules"])
        n_ridges += sum(r["rule"] == "ridge_max_spacing_mm" for r in check["rules"])
        meshed.append(step.name)
    assert len(meshed) >= MIN_MESHED, (meshed, timed_out)
    assert n_circles >= 40 and n_ridges >= 40, (n_circles, n_ridges)
