"""Identifier: recovery of known parameters from synthetic logs, robustness, reporting."""

from __future__ import annotations

import numpy as np
import pytest

from aotfit import synth
from aotfit.data import prepare
from aotfit.errors import LogFormatError
from aotfit.identify import fit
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
    from aotfit.data import prepare

    truth = dict(mu_c=0.25, sigma0=1.5e5, alpha=1.0)
    log = synth.shaker("dahl", truth, seed=4, frequency=8.0, amplitude=3e-4, duration=40.0)
    data = prepare([log])
    sub = data.windows(32000)
    assert sub.n == 32000 and len(sub.series.starts) - 1 == 8
    res = fit("dahl", data, seed=0)
    assert res.metrics["n"] == 80000
    for k, v in truth.items():
        assert res.params[k].value == pytest.approx(v, rel=0.01), k
