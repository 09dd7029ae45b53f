"""Job functions for tests/test_workers.py (a module, so that spawned workers can import them)."""

from __future__ import annotations

import os
import time
from pathlib import Path

from ffc_cad.workers import FinalError


def hang_unless_fallback(job: tuple[str, str], attempt: str) -> int:
    """Write this worker's pid to ``job[0]/<pid>``; attempt "gmsh-hang" starts gmsh and never returns."""
    folder, kind = job
    Path(folder, str(os.getpid())).write_text(attempt)
    if attempt == "gmsh-hang":
        import gmsh

        gmsh.initialize(readConfigFiles=False, interruptible=False)
        while True:  # a stand-in for gmsh looping on a B-spline face: no error, no end
            time.sleep(0.05)
    if kind == "small":
        raise FinalError("too small for key points")
    if kind == "broken":
        raise RuntimeError(f"cannot mesh with {attempt}")
    return os.getpid()
