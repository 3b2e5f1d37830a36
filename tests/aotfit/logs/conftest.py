"""Paths the log-reading tests share: the bundled profiles and the shared real file."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
PROFILES = ROOT / "datasets" / "profiles"
REAL = ROOT.parent / "shared" / "realdata" / "frictionmodels_test_data_2.txt"


@pytest.fixture
def real_file() -> Path:
    """FrictionModels.jl's example data as published (skips where it is not checked out)."""
    if not REAL.exists():
        pytest.skip(f"no {REAL}")
    return REAL
