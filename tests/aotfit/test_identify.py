"""Identifier: recovery of known parameters from synthetic logs, robustness, reporting."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from aotfit import synth
from aotfit.data import prepare
from aotfit.errors import LogFormatError
from aotfit.identify import fit
from aotfit.logs import Log
from aotfit.models import parse_spec

SHORT = dict(stage_duration=60.0)  # 13 stages of 60 s at 20 Hz = 15 600 rows

CASES = [
    ("coulomb", "tribometer", dict(mu_c=0.27)),
    ("stribeck", "tribometer", dict(mu_c=0.22, mu_s=0.34, v_s=0.9e-3, delta=1.1)),
    (
        "stribeck+viscous",
        "tribometer",
        dict(mu_c=0.22, mu_s=0.34, v_s=0.9e-3, delta=1.1, c_v=150.0),
    ),
    ("dahl", "shaker", dict(mu_c=0.25, sigma0=1.5e5, alpha=1.0)),
    ("dahl+viscous", "shaker", dict(mu_c=0.25, sigma0=1.5e5, alpha=1.4, c_v=60.0)),
    ("lugre", "shaker", dict(mu_c=0.25, sigma0=1.5e5, sigma1=40.0)),
]
DYNAMIC = {"sigma0", "alpha", "sigma1"}


def _log(kind, spec, truth, seed):
    if kind == "tribometer":
        return synth.tribometer(spec, truth, seed=seed, noise=0.005, **SHORT)
    return synth.shaker(spec, truth, seed=seed, noise=0.005, frequency=8.0, amplitude=3e-4)


@pytest.mark.parametrize("spec,kind,truth", CASES, ids=[c[0] for c in CASES])
def test_recovers_known_parameters(spec, kind, truth):
    log = _log(kind, spec, truth, seed=11)
    res = fit(spec, [log], seed=0)
    assert res.success, res.message
    for name, true in truth.items():
        p = res.params[name]
        tol = 0.05 if name in DYNAMIC else 0.03
        rel = abs(p.value - true) / abs(true)
        assert rel <= tol, f"{spec}: {name} = {p.value:.5g}, truth {true:.5g} ({rel:.2%} off)"
        assert p.stderr is not None and p.stderr > 0, f"{name}: no stderr"
        z = abs(p.value - true) / p.stderr
        assert z <= 3.0, f"{spec}: {name} {p.value:.6g} ± {p.stderr:.3g}, truth {true} ({z:.1f} σ)"
    assert not [w for w in res.warnings if "identifiable" in w], res.warnings


@pytest.mark.slow
@pytest.mark.parametrize("spec,kind", [("stribeck", "tribometer"), ("dahl", "shaker")])
def test_pso_lsq_reaches_truth_rmse_for_random_truths(spec, kind):
    """20 seeded random truths within the bounds: pso+lsq matches the truth's rmse."""
    model = parse_spec(spec)
    rng = np.random.default_rng(2024)
    hits, report = 0, []
    for i in range(20):
        while True:  # a truth whose force never changes sign makes a log the reader refuses
            truth = model.random_values(rng)
            try:
                if kind == "tribometer":
                    log = synth.tribometer(spec, truth, seed=i, stage_duration=30.0)
                else:
                    log = synth.shaker(
                        spec, truth, seed=i, frequency=8.0, amplitude=3e-4, duration=1.5
                    )
                break
            except LogFormatError:
                continue
        data = prepare([log])
        truth_rmse = float(np.sqrt(np.mean((model.evaluate(truth, data.series) - data.y) ** 2)))
        res = fit(model, data, seed=i)
        ok = res.metrics["rmse"] <= 1.05 * truth_rmse
        hits += ok
        report.append(f"{i}: fit {res.metrics['rmse']:.4g} truth {truth_rmse:.4g}")
    assert hits >= 19, f"{spec}: {hits}/20 reached the truth's rmse\n" + "\n".join(report)


def test_joint_fit_shares_parameters_over_replicates():
    truth = dict(mu_c=0.2, mu_s=0.3, v_s=1.2e-3, delta=1.0)
    logs = [synth.tribometer("stribeck", truth, seed=s, stage_duration=30.0) for s in range(3)]
    single = fit("stribeck", logs[:1], seed=0)
    joint = fit("stribeck", logs, seed=0)
    assert joint.metrics["n"] == 3 * single.metrics["n"]
    assert len(joint.logs) == 3
    # three replicates: the standard error shrinks by about √3
    ratio = single.params["mu_c"].stderr / joint.params["mu_c"].stderr
    assert 1.4 < ratio < 2.2, ratio


def test_stage_means_mode_recovers_stribeck():
    truth = dict(mu_c=0.2, mu_s=0.3, v_s=1.2e-3, delta=1.0)
    log = synth.tribometer("stribeck", truth, seed=3, stage_duration=60.0)
    res = fit("stribeck", [log], stages=True, seed=0)
    assert res.mode == "stages"
    assert res.metrics["n"] == 26  # 13 stages × 2 directions
    for k, v in truth.items():
        assert res.params[k].value == pytest.approx(v, rel=0.03), k


def test_warnings_flag_unidentifiable_and_bound_parameters():
    # truth without a Stribeck drop: v_s and delta cannot be identified
    log = synth.tribometer("coulomb", dict(mu_c=0.25), seed=1, stage_duration=20.0)
    res = fit("stribeck", [log], seed=0)
    text = " ".join(res.warnings)
    assert "v_s" in text or "delta" in text, res.warnings


def _one_log(v, normal, force, n=2000):
    """A tribometer log of n samples at 100 Hz with the given velocity, load and force."""
    t = np.arange(n) / 100.0
    cols = {"time": t, "velocity": v, "normal_force": normal, "friction_force": force}
    return Log.from_arrays("tribometer", cols)


def _two_way(n=2000):
    """1 mm/s, reversing every 2 s, at 40 N."""
    t = np.arange(n) / 100.0
    return 1e-3 * np.where(np.floor(t / 2.0) % 2 == 0, 1.0, -1.0), np.full(n, 40.0)


def test_no_warning_on_a_clean_identifiable_fit(rng):
    v, normal = _two_way()
    log = _one_log(v, normal, 0.25 * normal * np.sign(v) + 0.05 * rng.standard_normal(v.size))
    res = fit("coulomb", [log], seed=0)
    assert res.warnings == ()
    assert res.params["mu_c"].value == pytest.approx(0.25, rel=1e-3)


def test_warning_at_a_bound_names_value_and_bound(rng):
    v, normal = _two_way()  # mu = 2, beyond coulomb's upper bound 1.5
    log = _one_log(v, normal, 2.0 * normal * np.sign(v) + 0.05 * rng.standard_normal(v.size))
    res = fit("coulomb", [log], seed=0)
    assert res.warnings == ("mu_c = 1.5 is at its upper bound 1.5",)
    assert [h["text"] for h in res.at_bound] == list(res.warnings)


def test_warning_strongly_correlated(rng):
    """One direction and a load that varies by ±2 %: mu_c·N and f0 nearly collinear."""
    n = 2000
    normal = 40.0 * (1 + 0.02 * np.sin(np.arange(n) / 50.0))
    force = 0.25 * normal + 0.5 + 0.02 * rng.standard_normal(n)
    res = fit("coulomb+offset", [_one_log(np.full(n, 1e-3), normal, force)], seed=0)
    r = float(res.correlation[0, 1])
    assert r < -0.95
    assert res.warnings == (f"mu_c and f0 are strongly correlated (r = {r:+.3f})",)
    assert res.params["f0"].value == pytest.approx(0.5, abs=0.1)


def test_warning_not_identifiable(rng):
    """One direction at a constant load: mu_c·N and f0 are the same column."""
    n = 2000
    normal = np.full(n, 40.0)
    force = 0.25 * normal + 0.5 + 0.02 * rng.standard_normal(n)
    res = fit("coulomb+offset", [_one_log(np.full(n, 1e-3), normal, force)], seed=0)
    assert res.warnings == (
        "mu_c is not identifiable from this data (no finite standard error)",
        "f0 is not identifiable from this data (no finite standard error)",
    )


def test_warning_poorly_identified(rng):
    """Both directions equally long, f0 truly zero: the noise is built so that its mean
    (the f0 estimate) is 0.3 of its standard error, whatever the random draws."""
    v, normal = _two_way()
    e = rng.standard_normal(v.size)
    sigma, n = 0.05, v.size
    e = sigma * (e - e.mean()) / e.std() + 0.3 * sigma / np.sqrt(n)
    res = fit("coulomb+offset", [_one_log(v, normal, 0.25 * normal * np.sign(v) + e)], seed=0)
    f0 = res.params["f0"]
    assert f0.value == pytest.approx(0.3 * sigma / np.sqrt(n), rel=0.05)
    assert res.warnings == (
        f"f0 is poorly identified: stderr {f0.stderr:.3g} exceeds its value {f0.value:.3g}",
    )


def test_lsq_only_and_pso_only_methods():
    truth = dict(mu_c=0.2, mu_s=0.3, v_s=1.2e-3, delta=1.0)
    log = synth.tribometer("stribeck", truth, seed=3, stage_duration=20.0)
    pso = fit("stribeck", [log], method="pso", seed=1)
    assert pso.covariance is None and all(p.stderr is None for p in pso.params.values())
    lsq = fit("stribeck", [log], method="lsq", start=pso.values)
    assert lsq.metrics["rmse"] <= pso.metrics["rmse"] * 1.0001
    assert lsq.params["mu_s"].value == pytest.approx(0.3, rel=0.03)


def test_seed_makes_fit_reproducible_and_restores_global_rng():
    log = synth.shaker("dahl", dict(mu_c=0.25, sigma0=1e5, alpha=1.0), seed=0, duration=1.0)
    np.random.seed(123)
    before = np.random.random()
    np.random.seed(123)
    a = fit("dahl", [log], seed=5, method="pso")
    after = np.random.random()
    b = fit("dahl", [log], seed=5, method="pso")
    assert before == after, "fit() must not consume numpy's global random stream"
    assert a.values == b.values


def test_to_dict_schema():
    log = synth.tribometer("coulomb", dict(mu_c=0.25), seed=1, stage_duration=10.0)
    d = fit("coulomb", [log], seed=0).to_dict()
    assert set(d) >= {
        "model",
        "method",
        "seed",
        "success",
        "message",
        "params",
        "metrics",
        "warnings",
        "logs",
        "elapsed_s",
    }
    assert set(d["metrics"]) == {"rmse", "nrmse", "r2", "aic", "bic", "n"}
    assert d["params"]["mu_c"]["unit"] == "-"
    assert d["logs"][0]["kind"] == "tribometer"


def test_pso_writes_no_report_log_and_leaves_logging_alone(tmp_path, monkeypatch):
    """pyswarms' Reporter would configure the root logger and write ./report.log."""
    import logging

    monkeypatch.chdir(tmp_path)
    before = list(logging.getLogger().handlers)
    log = synth.tribometer("coulomb", dict(mu_c=0.25), seed=1, stage_duration=5.0)
    fit("coulomb", [log], seed=0, method="pso", pso_iters=3)
    assert not (tmp_path / "report.log").exists()
    assert logging.getLogger().handlers == before


def test_long_dynamic_log_searches_on_windows_and_still_recovers():
    """80 000 samples of a Dahl shaker log: the swarm sees 8 windows, least squares all."""
    truth = dict(mu_c=0.25, sigma0=1.5e5, alpha=1.0)
    log = synth.shaker("dahl", truth, seed=4, frequency=8.0, amplitude=3e-4, duration=40.0)
    data = prepare([log])
    sub = data.windows(32000)
    assert sub.n == 32000 and len(sub.series.starts) - 1 == 8
    res = fit("dahl", data, seed=0)
    assert res.metrics["n"] == 80000
    for k, v in truth.items():
        assert res.params[k].value == pytest.approx(v, rel=0.01), k


# --------------------------------------------------------------------------- robust global search
#: a stribeck+viscous truth with a small Stribeck drop and delta 0.55: its 13-stage log (30 s
#: per stage) sends one swarm-plus-one-refinement (the identifier before restarts) into a local
#: optimum for seeds 0 and 3 (rmse 1.31 x the truth's)
HARD = dict(mu_c=0.34476, mu_s=0.36251, v_s=0.00204, delta=0.55038, c_v=74.31727)


@pytest.fixture(scope="module")
def hard_data():
    return prepare([synth.tribometer("stribeck+viscous", HARD, stage_duration=30.0, seed=2)])


def _truth_rmse(spec, truth, data):
    r = parse_spec(spec).bound(data.n_logs).evaluate(truth, data.series) - data.y
    return float(np.sqrt(np.mean(r**2)))


def test_a_single_refinement_is_not_enough_on_the_hard_log(hard_data):
    """The test below can fail: without restarts, seed 0 lands in the local optimum."""
    single = fit("stribeck+viscous", hard_data, seed=0, n_local=1, max_rounds=1)
    assert single.metrics["rmse"] > 1.2 * _truth_rmse("stribeck+viscous", HARD, hard_data)


def test_every_seed_reaches_the_optimum_on_the_hard_log(hard_data):
    truth_rmse = _truth_rmse("stribeck+viscous", HARD, hard_data)
    for seed in range(5):
        res = fit("stribeck+viscous", hard_data, seed=seed)
        assert res.metrics["rmse"] <= 1.001 * truth_rmse, (seed, res.values)
        assert res.agree >= 2 and res.restarts >= res.agree
        d = res.to_dict()
        assert d["restarts"] == res.restarts and d["agree"] == res.agree


SEED_CASES = [
    ("stribeck", "tribometer", dict(mu_c=0.18, mu_s=0.27, v_s=0.6e-3, delta=1.6)),
    ("stribeck+viscous", "tribometer", dict(mu_c=0.3, mu_s=0.36, v_s=1.5e-3, delta=0.7, c_v=90.0)),
    (
        "stribeck+drift",
        "tribometer",
        dict(mu_c=0.1, mu_s=0.137, v_s=1.3e-3, delta=1.88, d_mu=-0.054, tau=140.0),
    ),
    ("dahl", "shaker", dict(mu_c=0.3, sigma0=4e5, alpha=0.6)),
    ("dahl+viscous", "shaker", dict(mu_c=0.2, sigma0=2e5, alpha=2.0, c_v=120.0)),
    ("lugre", "shaker", dict(mu_c=0.35, sigma0=6e5, sigma1=30.0)),
]


@pytest.mark.slow
@pytest.mark.parametrize("spec,kind,truth", SEED_CASES, ids=[c[0] for c in SEED_CASES])
def test_seeds_0_to_4_all_reach_the_optimum(spec, kind, truth):
    if kind == "tribometer":
        log = synth.tribometer(spec, truth, stage_duration=60.0, seed=1)
    else:
        log = synth.shaker(spec, truth, seed=1, frequency=9.0, amplitude=2.5e-4, start="rest")
    data = prepare([log])
    truth_rmse = _truth_rmse(spec, truth, data)
    ratios = [fit(spec, data, seed=s).metrics["rmse"] / truth_rmse for s in range(5)]
    assert max(ratios) <= 1.01, ratios


# --------------------------------------------------------------------------- initial state
REST_CASES = [
    ("dahl", dict(mu_c=0.25, sigma0=1.5e5, alpha=1.0)),
    ("dahl+viscous", dict(mu_c=0.25, sigma0=1.5e5, alpha=1.3, c_v=80.0)),
    ("dahl+asymmetry", dict(mu_c=0.25, sigma0=1.5e5, alpha=0.8, k_asym=0.08)),
]


@pytest.mark.parametrize("spec,truth", REST_CASES, ids=[c[0] for c in REST_CASES])
def test_logs_that_start_from_rest_fit_to_the_noise_with_the_truth(spec, truth):
    """F = 0 at t = 0: the state starts at the measured force, not at the sliding level."""
    log = synth.shaker(spec, truth, seed=3, start="rest")
    assert abs(log.friction[0]) < 0.05 * np.max(np.abs(log.friction))
    data = prepare([log])
    res = fit(spec, data, seed=0)
    assert res.metrics["rmse"] <= 1.001 * _truth_rmse(spec, truth, data)
    for name, true in truth.items():
        assert res.params[name].value == pytest.approx(true, rel=0.03), name
    # the first 0.25 s carry no more error than the rest
    early = data.series.t < 0.25
    assert np.sqrt(np.mean(res.residuals[early] ** 2)) < 1.5 * res.metrics["rmse"]


def test_the_old_sliding_start_misfits_a_log_from_rest():
    """What the rule fixes: starting the state at the sliding level on a log from rest."""
    truth = REST_CASES[0][1]
    data = prepare([synth.shaker("dahl", truth, seed=3, start="rest")])
    model = parse_spec("dahl")
    unknown = dataclasses.replace(data.series, f_start=np.full(1, np.nan))
    sliding = model.evaluate(truth, unknown)
    early = data.series.t < 0.25
    assert np.sqrt(np.mean((sliding - data.y)[early] ** 2)) > 5 * _truth_rmse("dahl", truth, data)


def test_fit_records_the_sliding_speeds_it_saw():
    """constants.v_min / v_max: what aotsim compares with the wall's speeds (aotsim.field.flags)."""
    log = synth.tribometer(
        "stribeck",
        dict(mu_c=0.25, mu_s=0.35, v_s=1e-3, delta=1.4),
        velocities_mm_s=(0.2, 1.0, 4.0),
        stage_duration=20.0,
        seed=1,
    )
    res = fit("stribeck", [log], seed=0)
    c = res.to_dict()["constants"]
    assert c["v_max"] == pytest.approx(4e-3, rel=0.02)
    assert c["v_min"] == pytest.approx(2e-4, rel=0.1)
    from aotsim.field.flags import fitted_range

    rng = fitted_range({"provenance": {"constants": c}, "constants": c})
    assert rng.v_max == pytest.approx(c["v_max"]) and rng.source == "constants.v_max"
