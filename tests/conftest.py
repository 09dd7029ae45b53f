"""Shared test fixtures."""

from __future__ import annotations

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
