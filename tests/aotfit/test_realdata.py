"""The published real files (datasets/real/, bundled), read as published.

The reciprocating log is FrictionModels.jl's example data (MIT).

The file's friction force has the opposite sign to aotkit's convention and nothing says
so; the reader must notice (``--force-sign auto``), and the identify -> diagnose loop must
then find the pre-sliding hysteresis that dominates it. The commands run as a user runs
them, in a fresh process, and nothing may reach stderr (no numpy warnings).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.realfiles import RECIPROCATING as FILE
from tests.realfiles import VELOCITY_STEP


def _aotfit(*args: str, tmp_path: Path) -> dict:
    res = subprocess.run(
        [sys.executable, "-m", "aotfit.cli", *args, "--json"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=900,
    )
    assert res.returncode == 0, res.stderr[-3000:]
    assert res.stderr == "", res.stderr[-3000:]
    return json.loads(res.stdout)


@pytest.fixture(scope="module")
def diagnosis(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("real")
    return _aotfit("diagnose", str(FILE), "--model", "coulomb", tmp_path=tmp)


def test_diagnose_reports_the_sign_flip(diagnosis):
    text = json.dumps(diagnosis)
    assert '"flipped": true' in text
    assert any("flipped" in w for w in diagnosis["warnings"])


def test_diagnose_names_presliding_first_and_cuts_the_error_fivefold(diagnosis):
    top = diagnosis["findings"][0]
    assert top["effect"] in ("dahl", "lugre")
    assert top["rmse_after"] <= 0.2 * top["rmse_before"]
    assert diagnosis["verdict"] == f"missing: {top['effect']}"


@pytest.mark.slow
def test_dahl_fit_reaches_the_published_quality_and_is_stored_with_its_reading(tmp_path):
    db = tmp_path / "p.sqlite"
    fit = _aotfit("fit", str(FILE), "--model", "dahl", "--db", str(db), tmp_path=tmp_path)
    assert fit["metrics"]["rmse"] <= 0.30
    assert fit["level_kind"] == "coefficient"  # the file has a normal-force column
    assert fit["agree"] >= 2
    (log,) = fit["logs"]
    assert log["sha256"] and log["provenance"]["sign"]["flipped"] is True
    assert log["provenance"]["sign"]["positive_work_share"] > 0.6
    shown = _aotfit("db", "show", str(fit["fit_id"]), "--db", str(db), tmp_path=tmp_path)
    assert "flipped" in json.dumps(shown)


def test_as_is_keeps_the_published_sign_and_coulomb_fails(tmp_path):
    fit = _aotfit(
        "fit", str(FILE), "--model", "coulomb", "--force-sign", "as-is", tmp_path=tmp_path
    )
    assert '"flipped": true' not in json.dumps(fit["sign"])
    assert any("bound" in w for w in fit["warnings"])  # mu_c at its lower bound, as reported


def test_the_velocity_step_reads_as_published():
    """steadystate's sepiolite step: units in parentheses, velocity from the displacement."""
    import numpy as np

    from aotfit.logs import read_log

    log = read_log(VELOCITY_STEP)
    assert log.n_rows == 16466 and log.velocity_derived
    assert log.provenance["columns"]["displacement"] == "Displ(microns)"
    # the load point's 0.2 -> 2 µm/s, read from microns per second into SI
    assert np.median(log.v[:3000]) == pytest.approx(0.2e-6, rel=0.02)
    assert np.median(log.v[-3000:]) == pytest.approx(2.0e-6, rel=0.02)
    assert 0.3 < np.median(log.mu) < 0.8  # a friction coefficient column, read as such
