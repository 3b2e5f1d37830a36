"""Lab → wall friction (aotsim/case/friction.py): nuisance terms dropped, force-level sets
refused."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from aotsim.errors import CaseError
from aotsim.case.friction import from_parameter_set

ROOT = Path(__file__).resolve().parents[2]


def _stribeck_viscous(**extra):
    return {
        "model": "stribeck+viscous",
        "params": {"mu_c": 0.2, "mu_s": 0.28, "v_s": 1e-3, "delta": 1.0, "c_v": 30.0},
        "constants": {"n_ref": 40.0},
        "combo": "G105/OBM/shale",
        **extra,
    }


def test_replicate_term_is_dropped_and_rep_params_ignored():
    """A joint fit with one level factor per log: the wall takes the mean replicate (factor 1)."""
    plain = from_parameter_set(_stribeck_viscous())
    joint = _stribeck_viscous(model="stribeck+replicate+viscous")
    joint["params"] |= {"rep_1": {"value": 1.03, "stderr": 0.004}, "rep_2": 0.98}
    wf = from_parameter_set(joint)
    assert wf.model == "stribeck+viscous"
    for k in ("mu_c", "mu_s", "v_s", "delta", "c_v_per_n"):
        assert getattr(wf, k) == getattr(plain, k), k
    assert any("replicate dropped" in n for n in wf.notes), wf.notes


def test_force_level_set_is_refused_with_one_line(tmp_path):
    """level_kind = "force" (fitted without a normal force): refused, naming the set and the fix."""
    pset = _stribeck_viscous(level_kind="force", provenance={"fit_id": 12})
    with pytest.raises(CaseError) as exc:
        from_parameter_set(pset)
    msg = str(exc.value)
    assert "G105/OBM/shale (fit 12)" in msg and "without a normal force" in msg, msg
    assert "forces in N, not friction coefficients" in msg and "--normal-load" in msg, msg
    assert from_parameter_set(_stribeck_viscous(level_kind="coefficient")).mu_c == 0.2
    # through the command line: one line on stderr, exit code 2
    f = tmp_path / "sets.json"
    f.write_text(json.dumps({"format": "aotkit-parameter-sets", "sets": [pset]}))
    case = ROOT / "tests" / "aotsim" / "data" / "short.toml"
    r = subprocess.run(
        [sys.executable, "-m", "aotsim.cli", "run", str(case), "--params", str(f), "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 2 and r.stdout == "", r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "fit 12" in lines[0] and "--normal-load" in lines[0], r.stderr
