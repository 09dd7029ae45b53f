"""Test-only stand-ins for misbehaving parts in ``ffc batch`` (imported by worker processes by name).

They wrap the real per-part task: a part whose name contains ``hang`` sleeps far past any time limit
(a gmsh loop stand-in), one whose name contains ``crash`` kills its worker process (an OCCT
segfault stand-in); every other part is classified for real.
"""

from __future__ import annotations

import os
import time

from ffc_cad.batch.task import PartJob, PartResult, classify_job


def misbehaving(job: PartJob) -> PartResult:
    if "hang" in job.name:
        time.sleep(3600)
    if "crash" in job.name:
        os._exit(70)
    return classify_job(job)
