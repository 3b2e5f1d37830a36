"""The bundled real velocity step (steadystate's sepiolite gouge, 0.2 -> 2 µm/s at 30 MPa),
diagnosed as a user would: ``aotfit diagnose FILE --model coulomb``.

Acceptance of issue 20: rate_state named first (through the rig's stiffness, fitted: the
displacement is the load point's), its refit's rmse below the best static speed law's,
a, b and D_c with finite standard errors, evidence worded for a velocity step.
"""

from __future__ import annotations

import math

import pytest

from aotfit.diagnose import diagnose
from aotfit.logs import read_log
from tests.realfiles import VELOCITY_STEP

STATIC_SPEED_LAWS = ("stribeck", "viscous")


@pytest.fixture(scope="module")
def diagnosis():
    return diagnose("coulomb", [read_log(VELOCITY_STEP)], seed=0)


@pytest.mark.slow
def test_rate_state_is_named_first(diagnosis):
    top = diagnosis.findings[0]
    assert top.effect == "rate_state"
    assert "rig_stiffness" in top.suggested_model  # coupled to the load point
    assert "after each velocity step" in top.evidence and "reversal" not in top.evidence


@pytest.mark.slow
def test_rate_state_beats_every_static_speed_law(diagnosis):
    by_effect = {f.effect: f for f in diagnosis.tested}
    static = [by_effect[n].rmse_after for n in STATIC_SPEED_LAWS if n in by_effect]
    assert static, "no static speed law was tested"
    assert by_effect["rate_state"].rmse_after < min(static)


@pytest.mark.slow
def test_a_b_d_c_have_finite_standard_errors(diagnosis):
    fit = diagnosis.findings[0].fit
    for name in ("a", "b", "d_c", "k_rig"):
        se = fit.params[name].stderr
        assert se is not None and math.isfinite(se) and se < abs(fit.params[name].value), name
