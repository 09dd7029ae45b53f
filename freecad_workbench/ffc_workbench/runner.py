"""Find and call the ``ffc`` command line tool, always in its own process.

FreeCAD's Python, NumPy and OCCT never mix with the project's: the workbench only passes files
(BREP/STEP, JSON) to ``ffc`` and reads JSON back.

Which ``ffc``: the environment variable ``FFC_EXECUTABLE``, else the FreeCAD parameter
``User parameter:BaseApp/Preferences/Mod/FFC/FfcExecutable``, else detected: ``ffc`` on ``PATH``
(checked to be this project's tool: ``ffc --help`` mentions ``classify``), else ``.venv/bin/ffc``
in the repository that holds this workbench folder (symlinks followed).

Two ways to run: :func:`run_sync` (``subprocess``, for ``freecadcmd`` and tests) and :func:`run_gui`
(``QProcess`` with a progress dialog and a Cancel button, the GUI stays responsive). Both have a time
limit and raise :class:`FFCRunError` with a one-paragraph message on any failure.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

ENV_VAR = "FFC_EXECUTABLE"
_DROP_ENV = ("PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP", "PYTHONEXECUTABLE", "PYTHONNOUSERSITE",
             "PYTHONUSERBASE", "VIRTUAL_ENV", "__PYVENV_LAUNCHER__")
_checked_path_candidates: dict[str, bool] = {}


class FFCRunError(RuntimeError):
    """The CLI is missing, failed, timed out, was cancelled or wrote unusable output."""


@dataclass
class RunResult:
    args: list[str]
    returncode: int
    stdout: str
    stderr: str
    elapsed_s: float


def repo_candidate() -> Path:
    """``<repo>/.venv/bin/ffc`` for the repository this workbench folder lives in (symlinks resolved)."""
    here = Path(os.path.realpath(__file__))  # <repo>/freecad_workbench/ffc_workbench/runner.py
    return here.parents[2] / ".venv" / "bin" / "ffc"


def _setting() -> str:
    try:
        from ffc_workbench import prefs

        return prefs.executable_setting()
    except Exception:  # noqa: BLE001 - outside FreeCAD
        return ""


def _is_executable(p: str | Path) -> bool:
    return os.path.isfile(p) and os.access(p, os.X_OK)


def _looks_like_ffc_cad(exe: str) -> bool:
    """Another package (the FEniCS form compiler) also installs an ``ffc`` command: ask the candidate."""
    if exe in _checked_path_candidates:
        return _checked_path_candidates[exe]
    try:
        proc = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=30, env=clean_env())
        ok = proc.returncode == 0 and "classify" in (proc.stdout + proc.stderr)
    except (OSError, subprocess.SubprocessError):
        ok = False
    _checked_path_candidates[exe] = ok
    return ok


def find_executable() -> str:
    """The ``ffc`` command to run (absolute path). Raises :class:`FFCRunError` naming what was tried."""
    tried = []
    env = os.environ.get(ENV_VAR, "").strip()
    if env:
        if _is_executable(env):
            return os.path.abspath(env)
        raise FFCRunError(f"{ENV_VAR}={env} is not an executable file. Fix or unset the variable.")
    setting = _setting()
    if setting:
        if _is_executable(setting):
            return os.path.abspath(setting)
        raise FFCRunError(
            f"The ffc executable set in FreeCAD's parameters (Mod/FFC/FfcExecutable = {setting}) "
            "does not exist or is not executable. Change it in Tools > Edit parameters.")
    on_path = shutil.which("ffc")
    if on_path:
        if _looks_like_ffc_cad(on_path):
            return os.path.abspath(on_path)
        tried.append(f"{on_path} (on PATH, but not the ffc-cad tool)")
    else:
        tried.append("ffc on PATH")
    cand = repo_candidate()
    if _is_executable(cand):
        return str(cand)
    tried.append(str(cand))
    raise FFCRunError(
        "The ffc command line tool was not found (tried: " + "; ".join(tried) + "). Install ffc-cad "
        f"(pip install -e '.[build123d]' in the repository), or set the environment variable {ENV_VAR}, or the "
        "FreeCAD parameter BaseApp/Preferences/Mod/FFC/FfcExecutable to its path.")


def clean_env() -> dict[str, str]:
    """The environment for the CLI: FreeCAD's Python settings removed so the CLI uses its own venv."""
    env = {k: v for k, v in os.environ.items() if k not in _DROP_ENV}
    env.setdefault("PYTHONUNBUFFERED", "1")
    return env


def error_line(stderr: str) -> str:
    """The CLI's ``error: ...`` line (its contract for exit 2), else the last non-empty stderr line."""
    lines = [ln.strip() for ln in (stderr or "").splitlines() if ln.strip()]
    for ln in reversed(lines):
        if ln.startswith("error:"):
            return ln
    return lines[-1] if lines else "(no message on stderr)"


#: ``ffc classify`` exit code: outputs written, some features not classified (listed in the report)
SOME_FEATURES_FAILED = 3


def check_result(res: RunResult) -> RunResult:
    partial = res.returncode == SOME_FEATURES_FAILED and len(res.args) > 1 and res.args[1] == "classify"
    if res.returncode != 0 and not partial:
        what = "bad input" if res.returncode == 2 else f"exit code {res.returncode}"
        raise FFCRunError(f"ffc {res.args[1] if len(res.args) > 1 else ''} failed ({what}): "
                          f"{error_line(res.stderr)}")
    return res


def run_sync(args: list[str], timeout: float, exe: str | None = None) -> RunResult:
    """Run ``ffc ARGS`` and wait (no GUI). Raises :class:`FFCRunError` on any failure."""
    exe = exe or find_executable()
    full = [exe, *[str(a) for a in args]]
    t0 = time.monotonic()
    try:
        # own process group, so a time-out also stops the CLI's worker processes
        proc = subprocess.Popen(full, stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL,
                                text=True, env=clean_env(), start_new_session=True)
    except OSError as exc:
        raise FFCRunError(f"cannot start {exe}: {exc.strerror or exc}") from None
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        _kill_group(proc)
        raise FFCRunError(f"ffc {args[0]} did not finish within {timeout:.0f} s and was stopped.") from None
    except BaseException:
        _kill_group(proc)
        raise
    return check_result(RunResult(full, proc.returncode, out, err, time.monotonic() - t0))


def _descendants(pid: int) -> list[int]:
    """Child processes of ``pid``, recursively (Linux /proc; empty elsewhere)."""
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        try:
            with open(f"/proc/{p}/task/{p}/children") as fh:
                kids = [int(k) for k in fh.read().split()]
        except (OSError, ValueError):
            kids = []
        out.extend(kids)
        todo.extend(kids)
    return out


def _kill_qprocess(proc) -> None:
    import signal

    pid = int(proc.processId() or 0)
    for child in reversed(_descendants(pid) if pid else []):
        try:
            os.kill(child, signal.SIGKILL)
        except OSError:
            pass
    proc.kill()
    proc.waitForFinished(3000)


def _kill_group(proc) -> None:
    import signal

    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (OSError, AttributeError):
        proc.kill()
    try:
        proc.communicate(timeout=5)
    except Exception:  # noqa: BLE001
        pass


def run_gui(args: list[str], timeout: float, title: str = "FFC", text: str = "Running ffc...",
            exe: str | None = None, parent=None) -> RunResult:
    """Run ``ffc ARGS`` with ``QProcess`` while a progress dialog keeps the GUI responsive.

    The dialog has a Cancel button; the run is killed on cancel or when ``timeout`` seconds pass.
    """
    from PySide import QtCore, QtGui  # FreeCAD's PySide shim (Qt5)

    exe = exe or find_executable()
    full = [exe, *[str(a) for a in args]]
    proc = QtCore.QProcess()
    penv = QtCore.QProcessEnvironment()
    for k, v in clean_env().items():
        penv.insert(k, v)
    proc.setProcessEnvironment(penv)
    if parent is None:
        try:
            import FreeCADGui

            parent = FreeCADGui.getMainWindow()
        except Exception:  # noqa: BLE001
            parent = None
    dlg = QtGui.QProgressDialog(text, "Cancel", 0, 0, parent)
    dlg.setWindowTitle(title)
    dlg.setWindowModality(QtCore.Qt.WindowModal)
    dlg.setMinimumDuration(300)
    dlg.setValue(0)
    t0 = time.monotonic()
    proc.start(exe, full[1:])
    try:
        if not proc.waitForStarted(10000):
            raise FFCRunError(f"cannot start {exe}: {proc.errorString()}")
        while not proc.waitForFinished(100):
            QtGui.QApplication.processEvents(QtCore.QEventLoop.AllEvents, 50)
            elapsed = time.monotonic() - t0
            dlg.setLabelText(f"{text}\n{elapsed:.0f} s")
            if dlg.wasCanceled():
                _kill_qprocess(proc)
                raise FFCRunError(f"ffc {args[0]} was cancelled.")
            if elapsed > timeout:
                _kill_qprocess(proc)
                raise FFCRunError(f"ffc {args[0]} did not finish within {timeout:.0f} s and was stopped.")
            if proc.state() == QtCore.QProcess.NotRunning:
                break
    finally:
        dlg.reset()
        dlg.close()
        dlg.deleteLater()
    out = bytes(proc.readAllStandardOutput()).decode("utf-8", "replace")
    err = bytes(proc.readAllStandardError()).decode("utf-8", "replace")
    if proc.exitStatus() != QtCore.QProcess.NormalExit:
        raise FFCRunError(f"ffc {args[0]} crashed: {error_line(err)}")
    return check_result(RunResult(full, int(proc.exitCode()), out, err, time.monotonic() - t0))


_TEXTS = {"classify": "Classifying features with ffc...", "train": "Training a model with ffc train...",
          "faces": "Reading faces with ffc...", "extract": "Finding features with ffc extract..."}


def run(args: list[str], timeout: float, title: str = "FFC", text: str | None = None) -> RunResult:
    """:func:`run_gui` when FreeCAD's GUI is up, else :func:`run_sync`."""
    text = text or _TEXTS.get(str(args[0]) if args else "", "Running ffc...")
    try:
        import FreeCAD

        gui = bool(FreeCAD.GuiUp)
    except Exception:  # noqa: BLE001
        gui = False
    if gui and not os.environ.get("FFC_NO_QPROCESS"):
        return run_gui(args, timeout, title, text)
    return run_sync(args, timeout)


def load_json(path: str | Path, what: str):
    """Read a JSON file the CLI wrote; :class:`FFCRunError` if it is missing or not JSON."""
    p = Path(path)
    try:
        return json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise FFCRunError(f"ffc reported success but wrote no {what} ({p}).") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise FFCRunError(f"the {what} written by ffc is not valid JSON ({p}: {exc}).") from None


def parse_json_text(text: str, what: str):
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise FFCRunError(f"the {what} printed by ffc is not valid JSON ({exc}).") from None
