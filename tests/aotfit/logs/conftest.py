"""Paths the log-reading tests share: the bundled profiles and the bundled real file."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.realfiles import RECIPROCATING, ROOT

PROFILES = ROOT / "datasets" / "profiles"


@pytest.fixture
def real_file() -> Path:
    """FrictionModels.jl's example data as published (datasets/real/, bundled)."""
    return RECIPROCATING
