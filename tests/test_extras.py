"""Optional dependencies fail only when used, naming the extra; the core imports none of them.

An absent package is simulated in a real subprocess by ``sys.modules[name] = None`` (Python then raises
``ModuleNotFoundError`` for it, exactly as when it is not installed).
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from ffc_cad.extras import Extra, MissingExtra, require

REPO = Path(__file__).resolve().parents[1]


def _run_without(missing: list[str], code: str) -> subprocess.CompletedProcess:
    prelude = "import sys\n" + "".join(f"sys.modules[{m!r}] = None\n" for m in missing)
    return subprocess.run([sys.executable, "-c", prelude + textwrap.dedent(code)], capture_output=True,
                          text=True, timeout=300, cwd=REPO)


def test_require_names_the_extra_and_is_an_import_error():
    with pytest.raises(MissingExtra, match=r"^the gallery needs no_such_pkg: pip install 'ffc-cad\[plots\]'$"):
        require("no_such_pkg.sub", Extra.PLOTS, "the gallery")
    assert issubclass(MissingExtra, ImportError)
    assert require("json", Extra.PLOTS, "x").dumps([1]) == "[1]"


def test_require_does_not_hide_a_broken_install(tmp_path, monkeypatch):
    (tmp_path / "broken_pkg_ffc").mkdir()
    (tmp_path / "broken_pkg_ffc" / "__init__.py").write_text("import no_such_dependency_ffc\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(ModuleNotFoundError) as err:
        require("broken_pkg_ffc", Extra.MESHES, "x")
    assert not isinstance(err.value, MissingExtra) and err.value.name == "no_such_dependency_ffc"


def test_core_classifies_without_build123d_pymeshlab_matplotlib(samples_dir, tmp_path):
    out = tmp_path / "labeled.step"
    proc = _run_without(["build123d", "pymeshlab", "matplotlib"], f"""
        import ffc_cad
        r = ffc_cad.classify({str(samples_dir / 'bracket.step')!r}, {str(samples_dir / 'bracket.features.json')!r},
                             out_step={str(out)!r})
        assert set(r.labels().values()) <= {{"boss", "rib", "other"}}, r.labels()
        for m in ("build123d", "pymeshlab", "matplotlib"):
            assert sys.modules[m] is None, m  # never imported for real
        print(len(r.features))
    """)
    assert proc.returncode == 0, proc.stderr
    assert int(proc.stdout.split()[-1]) > 0 and out.stat().st_size > 0


@pytest.mark.parametrize(
    ("missing", "argv", "message"),
    [
        ("build123d", ["synth", "{tmp}/data", "--count", "1"], "ffc synth needs build123d: pip install 'ffc-cad[synth]'"),
        ("pymeshlab", ["classify", "{tmp}/part.stl"], "reading STL/OBJ/PLY meshes needs pymeshlab: pip install 'ffc-cad[meshes]'"),
        ("OCP", ["faces", "{samples}/bracket.step"], "reading CAD parts needs OCP: pip install 'ffc-cad[build123d]', "
                                                     "or 'ffc-cad[cadquery]' beside CadQuery 2.8"),
    ],
)
def test_cli_without_an_extra_says_which_to_install(missing, argv, message, tmp_path, samples_dir):
    (tmp_path / "part.stl").write_text("solid t\nendsolid t\n")
    args = [a.format(tmp=tmp_path, samples=samples_dir) for a in argv]
    proc = _run_without([missing], f"""
        from ffc_cad.cli import main
        sys.exit(main({args!r}))
    """)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip() == f"error: {message}"
    assert not (tmp_path / "data").exists()


def test_samples_builder_without_build123d_exits_with_the_extra(tmp_path):
    proc = _run_without(["build123d"], f"""
        import runpy
        sys.argv = ["make_samples.py"]
        runpy.run_path({str(REPO / 'samples' / 'make_samples.py')!r}, run_name="__main__")
    """)
    assert proc.returncode == 2
    assert proc.stderr.strip() == "error: samples/make_samples.py needs build123d: pip install 'ffc-cad[synth]'"
