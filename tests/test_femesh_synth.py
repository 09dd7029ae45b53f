"""Feature-rule meshing with the check on generated parts (``ffc synth``, map labels): the rules are
met on >= 20 of them. A part that gmsh itself cannot mesh (it loops on some generated B-spline faces,
with or without rules) must fail with the one-line timeout error, and is counted apart."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from ffc_cad.api import mesh_part
from ffc_cad.errors import InputError
from test_femesh import assert_rules_met

N_PARTS = 22  #: generated; at least 20 must mesh
MIN_MESHED = 20


@pytest.fixture(scope="module")
def generated(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("synth")
    res = subprocess.run([sys.executable, "-m", "ffc_cad", "synth", str(d), "--count", str(N_PARTS), "--seed", "7"],
                         capture_output=True, text=True, timeout=900, env={**os.environ, "FFC_WORKERS": "1"})
    assert res.returncode == 0, res.stderr
    return d


@pytest.mark.slow
def test_generated_parts_meet_the_rules(generated: Path) -> None:
    # the default FFC_MESH_TIMEOUT (240 s per 100 faces): a shorter one fails sound parts on a loaded machine
    meshed, timed_out, n_circles, n_ridges = [], [], 0, 0
    for step in sorted(generated.glob("*.step")):
        out = step.with_suffix(".inp")
        try:
            res = mesh_part(step, step.with_suffix(".features.json"), out=out, check=True)
        except InputError as exc:
            assert "did not finish meshing" in str(exc) and not out.exists(), (step.name, str(exc))
            timed_out.append(step.name)
            continue
        assert res.check is not None
        check = res.check.to_dict()
        assert_rules_met(json.loads(json.dumps(check)))
        n_circles += sum(r["rule"] == "nodes_around_step_deg" for r in check["rules"])
        n_ridges += sum(r["rule"] == "ridge_max_spacing_mm" for r in check["rules"])
        meshed.append(step.name)
    assert len(meshed) >= MIN_MESHED, (meshed, timed_out)
    assert n_circles >= 40 and n_ridges >= 40, (n_circles, n_ridges)
    print(f"{len(meshed)} parts meshed with the rules met ({n_circles} boss circles, {n_ridges} rib edges); "
          f"gmsh timed out on {timed_out}")
