"""Tests of aotfit.signatures: region breakdowns and residual signatures on planted residuals."""

from __future__ import annotations

import numpy as np
import pytest

from aotfit import synth
from aotfit.data import prepare
from aotfit.models import parse_spec
from aotfit.signatures import Features, contribution_signature, signature, where

S = dict(mu_c=0.25, mu_s=0.35, v_s=1e-3, delta=1.0)
V = (0.1, 0.3, 1.0, 3.0, 6.0)


@pytest.fixture(scope="module")
def tri():
    data = prepare(
        [synth.tribometer("stribeck", S, velocities_mm_s=V, stage_duration=30, noise=0.0)]
    )
    pred = parse_spec("stribeck").evaluate(S, data.series)
    return data, pred


def residual_for(data, extra):
    """Residual pred − y of a base model that misses the force ``extra``."""
    return -np.asarray(extra, dtype=float)


def test_where_names_the_reversal_window(rng):
    log = synth.shaker("coulomb", dict(mu_c=0.3), noise=0.0)
    data = prepare([log])
    f = Features(data)
    extra = np.where(f.tsr < 0.1 * f.half_period, 2.0, 0.0) + rng.normal(0, 0.01, data.n)
    regions = where(data, residual_for(data, extra), features=f)
    assert regions[0].region.startswith("the first") and "after each reversal" in regions[0].region
    assert regions[0].share > 0.9
    assert "% of the squared error is in the first" in regions[0].sentence()
    assert all(set(r.to_dict()) == {"region", "share", "rmse"} for r in regions)


@pytest.mark.parametrize("stage, speed", [(1, "0.0997"), (3, "0.995")])
def test_where_names_the_failing_stage_first(tri, rng, stage, speed):
    """The stage comes first, before the test-time window that holds the same samples."""
    data, pred = tri
    extra = np.where(data.stage == stage, 1.0, 0.0) + rng.normal(0, 0.01, data.n)
    regions = where(data, residual_for(data, extra))
    assert regions[0].region == f"velocity stage {stage} ({speed} mm/s)"
    assert regions[0].share > 0.999
    assert regions[1].region.startswith("test time") and regions[1].share > 0.999


def test_viscous_signature_reads_a_linear_rise(tri):
    data, pred = tri
    sig = signature("viscous", data, residual_for(data, 100.0 * data.series.v), pred)
    assert sig.strength > 0.9
    assert "rises linearly with |v|" in sig.text and "+0.09" in sig.text


def test_stribeck_signature_reads_a_fall_with_speed(tri):
    data, pred = tri
    extra = 2.0 * np.exp(-np.abs(data.series.v) / 5e-4) * np.sign(data.series.v)
    sig = signature("stribeck", data, residual_for(data, extra), pred)
    assert sig.strength > 0.8 and "falls with speed" in sig.text


def test_drift_signature_uses_within_stage_slopes(tri):
    data, pred = tri
    # a shift that ascends with the stage (speed) only: no within-stage trend, no drift
    step = 0.2 * data.stage * np.sign(data.series.v)
    assert signature("drift", data, residual_for(data, step), pred).strength < 0.05
    trend = 0.5 * np.exp(-data.series.t / 40.0) * np.sign(data.series.v)
    sig = signature("drift", data, residual_for(data, trend), pred)
    assert sig.strength > 0.3 and "5 of 5" in sig.text and "falls with test time" in sig.text


def test_asymmetry_and_offset_signatures(tri):
    data, pred = tri
    sig = signature("asymmetry", data, residual_for(data, 0.05 * np.abs(pred)), pred)
    assert "keeps its sign" in sig.text and sig.strength > 0.5
    sig = signature("offset", data, residual_for(data, np.full(data.n, 0.3)), pred)
    assert "+0.3 N forward" in sig.text


def test_generic_signature_for_user_terms():
    e = np.array([1.0, -1.0, 2.0])
    sig = contribution_signature("mine", -e, 0.9 * e)
    assert sig.strength == pytest.approx(0.99) and "99 %" in sig.text


def test_replicate_scatter_is_named_when_the_logs_differ_in_level():
    from aotfit.identify import fit

    truth = dict(mu_c=0.2, mu_s=0.28, v_s=1e-3, delta=1.0)

    def regions(scales):
        logs = [
            synth.tribometer(
                "stribeck",
                {k: (v * sc if k.startswith("mu") else v) for k, v in truth.items()},
                seed=i,
                stage_duration=8.0,
            )
            for i, sc in enumerate(scales)
        ]
        data = prepare(logs)
        res = fit("stribeck", data, seed=0)
        return where(data, res.residuals)

    scattered = [r for r in regions([0.98, 1.0, 1.02]) if r.partition == "logs"]
    assert scattered and scattered[0].share > 0.5, scattered
    assert "replicate scatter" in scattered[0].region and "4.0 %" in scattered[0].region
    same = [r for r in regions([1.0, 1.0, 1.0]) if r.partition == "logs"]
    assert not same, same
