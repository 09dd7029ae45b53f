"""Shared test fixtures."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
REALPARTS = SHARED / "realparts"
SAMPLES = REPO / "samples"


@pytest.fixture(scope="session")
def repo_dir() -> Path:
    return REPO


@pytest.fixture(scope="session")
def samples_dir() -> Path:
    return SAMPLES


@pytest.fixture(scope="session")
def realparts_dir() -> Path:
    """../shared/realparts; tests that use it skip when it is absent (a fresh clone has no shared/)."""
    if not REALPARTS.is_dir() or not any(REALPARTS.glob("*.st*p")):
        pytest.skip("../shared/realparts is absent")
    return REALPARTS

def pytest_ignore_collect(collection_path: Path) -> bool | None:
    """tests/cadquery_env/ runs in the CadQuery 2.8 venv of `make test-cq`; the build123d venv skips it."""
    if collection_path == REPO / "tests" / "cadquery_env" and importlib.util.find_spec("cadquery") is None:
        return True
    return None


@pytest.fixture(autouse=True)
def _sigpipe_ignored():
    """Keep Python's SIGPIPE disposition (ignored, so a write to a dead worker's pipe is an EPIPE error).

    Native libraries loaded in this process may install a default SIGPIPE handler; then a pipe to a
    worker that a test kills on purpose (ffc batch's crash and hang stand-ins) would end the whole run
    silently with exit 141 instead of failing one test.
    """
    import signal

    signal.signal(signal.SIGPIPE, signal.SIG_IGN)
    yield
