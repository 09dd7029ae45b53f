"""The helper process that builds parts for :func:`ffc_cad.synth.generate_dataset`.

Run as ``python -m ffc_cad.synth.worker``. It reads one JSON task per line on stdin and answers one
JSON line per task on its original stdout; OCCT's own prints are sent to stderr. A crash or hang inside
the geometry kernel (it happens, rarely, in fillets) then costs one attempt instead of the whole run.
A plain subprocess rather than ``multiprocessing``: ``spawn`` re-imports the caller's main script and
``fork`` can deadlock once OCCT's thread pool has started.
"""

from __future__ import annotations

import json
import os
import select
import subprocess
import sys
from pathlib import Path
from typing import Any

__all__ = ["Worker", "main"]

ATTEMPT_TIMEOUT_S = 180.0  #: an attempt that takes longer is treated as a kernel hang
PARENT_ENV = "FFC_SYNTH_PARENT"  #: the pid of the process that started the helper


def _encode(args: tuple[Any, ...]) -> str:
    family, seed, index, attempt, want, must_fit, out, stem = args
    return json.dumps({"family": getattr(family, "value", family), "seed": int(seed), "index": int(index),
                       "attempt": int(attempt), "want": None if want is None else [getattr(w, "value", w) for w in want],
                       "must_fit": bool(must_fit), "out": str(out), "stem": stem})


def _decode(line: str) -> tuple[Any, ...]:
    from ffc_cad.synth.types import Family, Label

    t = json.loads(line)
    want = None if t["want"] is None else [Label(w) for w in t["want"]]
    return (Family(t["family"]), t["seed"], t["index"], t["attempt"], want, t["must_fit"], Path(t["out"]), t["stem"])


class Worker:
    """A long-lived helper process, restarted after a crash or a hang."""

    def __init__(self) -> None:
        self.proc: subprocess.Popen[str] | None = None

    def _start(self) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "ffc_cad.synth.worker"], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL, text=True, bufsize=1, env={**os.environ, PARENT_ENV: str(os.getpid())},
        )

    def run(self, *args: Any) -> tuple[str, dict[str, Any]]:
        """Run one attempt (the arguments of :func:`ffc_cad.synth.attempt.attempt_part`) in the helper."""
        if self.proc is None or self.proc.poll() is not None:
            self._start()
        assert self.proc is not None and self.proc.stdin is not None and self.proc.stdout is not None
        try:
            self.proc.stdin.write(_encode(args) + "\n")
            self.proc.stdin.flush()
            ready, _, _ = select.select([self.proc.stdout], [], [], ATTEMPT_TIMEOUT_S)
            line = self.proc.stdout.readline() if ready else ""
        except (BrokenPipeError, OSError):
            line = ""
        if not line:
            self.close(kill=True)
            return "failed", {"error": "the geometry kernel crashed or hung"}
        status, info = json.loads(line)
        return status, info

    def close(self, kill: bool = False) -> None:
        """Stop the helper (politely unless ``kill``)."""
        proc, self.proc = self.proc, None
        if proc is None:
            return
        try:
            if not kill and proc.stdin is not None:
                proc.stdin.close()
                proc.wait(timeout=10)
        except (OSError, subprocess.TimeoutExpired):
            pass
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def _die_with_parent() -> None:
    """On Linux, have the kernel kill this helper when the process that started it dies.

    The helper notices a closed stdin only between attempts: a parent killed (Ctrl-C twice, ``kill -9``)
    while an attempt hangs in the kernel would otherwise leave it spinning on a core for ever.
    """
    if not sys.platform.startswith("linux"):
        return
    import ctypes
    import signal

    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL))  # 1 = PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return
    parent = os.environ.get(PARENT_ENV)
    if parent and os.getppid() != int(parent):  # the parent died before the call above
        os._exit(1)


def main() -> int:
    """Serve tasks until stdin closes (or, on Linux, until the parent dies)."""
    _die_with_parent()
    proto = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)  # OCCT and stray prints go to stderr, never into the protocol
    sys.stdout = sys.stderr
    from ffc_cad.synth.attempt import attempt_part

    for line in sys.stdin:
        if not line.strip():
            continue
        try:
            result = attempt_part(*_decode(line))
        except BaseException as exc:  # noqa: BLE001 - report anything to the parent
            result = ("failed", {"error": f"{exc.__class__.__name__}: {exc}"})
        proto.write(json.dumps(result) + "\n")
        proto.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
