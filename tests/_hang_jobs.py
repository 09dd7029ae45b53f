"""Job functions for tests/test_workers.py (a module, so that spawned workers can import them)."""

from __future__ import annotations

import os
import time
from pathlib import Path

from ffc_cad.workers import FinalError


def hang_unless_fallback(job: tuple[str, str], attempt: str) -> int:
    """Write this worker's pid to ``job[0]/<pid>``; attempt "gmsh-hang" starts gmsh and never returns,
    computing (as gmsh does when it loops on a B-spline face); "sleep-hang" never returns, waiting;
    "busy-<s>" computes for ``s`` CPU seconds, then goes on."""
    folder, kind = job
    Path(folder, str(os.getpid())).write_text(attempt)
    if attempt == "gmsh-hang":
        import gmsh

        gmsh.initialize(readConfigFiles=False, interruptible=False)
        while True:  # a stand-in for gmsh looping on a B-spline face: no error, no end
            sum(range(10_000))
    if attempt == "sleep-hang":
        while True:
            time.sleep(0.05)
    if attempt.startswith("busy-"):
        end = time.process_time() + float(attempt[5:])
        while time.process_time() < end:
            sum(range(10_000))
    if kind == "small":
        raise FinalError("too small for key points")
    if kind == "broken":
        raise RuntimeError(f"cannot mesh with {attempt}")
    return os.getpid()
