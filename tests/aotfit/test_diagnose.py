"""Tests of aotfit.diagnose: logs with one hidden effect, clean logs, the explain loop.

Every truth is made with :mod:`aotfit.synth`; the diagnoser is never told what
was hidden. Hidden effects change the friction force by 3–10 % of its level,
the noise is 0.5 % of it. Tribometer logs are shortened (5–7 stages from 0.1 to
6 mm/s, 30–60 s each) to keep the suite to a few minutes.
"""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest

from aotfit import synth
from aotfit.data import prepare
from aotfit.diagnose import (
    CV_MARGIN,
    DBIC_THRESHOLD,
    candidates,
    compare,
    cv_rmse,
    diagnose,
    explain,
    folds,
)
from aotfit.models import REGISTRY, load_user_terms, parse_spec

STRIBECK = dict(mu_c=0.25, mu_s=0.35, v_s=1e-3, delta=1.0)
DAHL = dict(mu_c=0.3, sigma0=2e5, alpha=1.0)
V7 = (0.1, 0.2, 0.4, 0.8, 1.5, 3.0, 6.0)
V5 = (0.1, 0.3, 1.0, 3.0, 6.0)
# a Stribeck curve that has levelled off by 2 mm/s, so that a viscous rise above it shows
VISCOUS_TRUTH = {**STRIBECK, "v_s": 5e-4, "c_v": 150.0}

# numerical trouble is a warning in the result, never a Python warning that reaches the user
pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")


def tri(spec, params, *, velocities=V7, duration=50.0, seed=1, **kw):
    return [
        synth.tribometer(
            spec, params, velocities_mm_s=velocities, stage_duration=duration, seed=seed, **kw
        )
    ]


def load_series(seed=1, beta=0.85, loads=(20.0, 40.0, 60.0, 80.0), n_ref=50.0):
    """Tribometer logs at four loads with mu ∝ (N/N_ref)^(beta-1).

    Made as stribeck logs with the mu levels scaled per load: synth evaluates
    each log on its own, so its load_exponent truth would take N_ref = that
    log's load and vanish.
    """
    out = []
    for i, load in enumerate(loads):
        f = (load / n_ref) ** (beta - 1.0)
        p = {**STRIBECK, "mu_c": STRIBECK["mu_c"] * f, "mu_s": STRIBECK["mu_s"] * f}
        out += tri("stribeck", p, duration=30.0, seed=10 * seed + i, normal_load=load)
    return out


# effect -> (base model, logs). Effect sizes as a fraction of the level:
# viscous 150 N·s/m · 6 mm/s = 0.9 N of ~10 N (9 %); stribeck (mu_s-mu_c)/mu_c ... at
# the lowest stage; asymmetry 5 %; drift d_mu/mu = 10 % at t=0 (tau 40 s, 5 stages of
# 60 s); dahl: pre-sliding at every reversal of a 0.2 mm shaker stroke; shaker viscous
# 100 N·s/m · 12.6 mm/s = 1.3 N of 12 N (10 %); load exponent beta = 0.85 over 20-80 N
# (±10 % of mu).
HIDDEN = {
    "viscous": ("stribeck", lambda: tri("stribeck+viscous", VISCOUS_TRUTH)),
    "stribeck": ("coulomb", lambda: tri("stribeck", {**STRIBECK, "mu_s": 0.275})),
    "asymmetry": ("stribeck", lambda: tri("stribeck+asymmetry", {**STRIBECK, "k_asym": 0.05})),
    "drift": (
        "stribeck",
        lambda: tri(
            "stribeck+drift",
            {**STRIBECK, "d_mu": -0.025, "tau": 40.0},
            velocities=V5,
            duration=60.0,
        ),
    ),
    "dahl": ("coulomb", lambda: [synth.shaker("dahl", DAHL, seed=1)]),
    "viscous-shaker": (
        "dahl",
        lambda: [synth.shaker("dahl+viscous", {**DAHL, "c_v": 100.0}, seed=1)],
    ),
    "load_exponent": ("stribeck", load_series),
}


@pytest.fixture(scope="module")
def hidden_results():
    cache = {}

    def get(case):
        if case not in cache:
            base, make = HIDDEN[case]
            logs = make()
            d = diagnose(base, logs)
            refined = None
            if d.top is not None:
                refined = diagnose(
                    d.top.suggested_model, logs, base=d.top.fit, base_cv=d.top.cv_rmse_after
                )
            cache[case] = (d, refined)
        return cache[case]

    return get


@pytest.mark.parametrize("case", list(HIDDEN))
def test_hidden_effect_is_found_and_fixes_the_fit(case, hidden_results):
    d, refined = hidden_results(case)
    effect = case.split("-")[0]
    assert d.verdict == f"missing: {effect}", [(f.effect, f.delta_bic) for f in d.tested]
    top = d.top
    assert top.effect == effect
    assert top.delta_bic < DBIC_THRESHOLD
    assert top.rmse_after <= 0.5 * top.rmse_before
    assert top.cv_rmse_after < top.cv_rmse_before * (1 - CV_MARGIN)
    assert parse_spec(top.suggested_model).has(effect)
    assert refined is not None and refined.verdict == "adequate", [
        (f.effect, f.delta_bic, f.cv_gain) for f in refined.tested if f.delta_bic < 0
    ]


def test_drift_signature_comes_from_within_stage_trends(hidden_results):
    d, _ = hidden_results("drift")
    sig = next(f for f in d.tested if f.effect == "drift").signature
    assert "within each velocity stage" in sig.text
    assert "5 of 5" in sig.text


def test_signatures_name_where_the_effect_shows(hidden_results):
    d, _ = hidden_results("viscous")
    assert "rises linearly with |v|" in d.top.evidence
    d, _ = hidden_results("dahl")
    assert "after each reversal" in d.top.evidence
    assert any("reversal" in r.region for r in d.where)
    d, _ = hidden_results("load_exponent")
    assert "normal load" in d.top.evidence
    assert any(r.region.startswith("normal load") for r in d.where)


def test_diagnosis_json_has_exactly_the_documented_keys(hidden_results):
    d, _ = hidden_results("viscous")
    doc = json.loads(json.dumps(d.to_dict()))
    assert set(doc) == {
        "model",
        "metrics",
        "where",
        "findings",
        "nuisance",
        "verdict",
        "at_bound",
        "suggested_model",
        "warnings",
        "sign",
        "candidates",
    }
    assert doc["at_bound"] == []
    assert all(
        set(c)
        == {
            "effect",
            "tested",
            "counted",
            "nuisance",
            "reason",
            "delta_bic",
            "rmse_after",
            "cv_rmse_after",
            "cv_gain",
            "evidence",
            "signature",
        }  # fmt: skip
        for c in doc["candidates"]
    )
    assert doc["suggested_model"] == d.top.suggested_model
    assert set(doc["sign"]) == {"flipped", "positive_work_share", "logs"}
    assert set(doc["metrics"]) == {"rmse", "nrmse", "aic", "bic", "cv_rmse"}
    assert all(set(r) == {"region", "share", "rmse"} for r in doc["where"])
    assert set(doc["findings"][0]) == {
        "effect",
        "suggested_model",
        "delta_bic",
        "rmse_before",
        "rmse_after",
        "cv_rmse_before",
        "cv_rmse_after",
        "evidence",
    }
    dbics = [f["delta_bic"] for f in doc["findings"]]
    assert dbics == sorted(dbics)


def _clean_verdicts(make, base, seeds=range(20)):
    out = []
    for seed in seeds:
        out.append(diagnose(base, make(seed)).verdict)
    return out


@pytest.mark.slow
def test_clean_tribometer_logs_are_adequate_in_19_of_20_seeds():
    verdicts = _clean_verdicts(lambda s: tri("stribeck", STRIBECK, seed=100 + s), "stribeck")
    assert verdicts.count("adequate") >= 19, verdicts


@pytest.mark.slow
def test_clean_shaker_logs_are_adequate_in_19_of_20_seeds():
    verdicts = _clean_verdicts(lambda s: [synth.shaker("dahl", DAHL, seed=100 + s)], "dahl")
    assert verdicts.count("adequate") >= 19, verdicts


@pytest.mark.slow
def test_clean_logs_from_rest_are_adequate_in_20_of_20_seeds():
    """A shaker run that starts from rest (F = 0 at t = 0) is no rate_state transient."""
    verdicts = _clean_verdicts(
        lambda s: [synth.shaker("dahl", DAHL, seed=200 + s, start="rest")], "dahl"
    )
    assert verdicts.count("adequate") == 20, verdicts


@pytest.mark.parametrize(
    "spec,extra,effect",
    [
        ("dahl+viscous", {"c_v": 100.0}, "viscous"),
        ("dahl+asymmetry", {"k_asym": 0.06}, "asymmetry"),
    ],
)
def test_hidden_term_in_a_log_from_rest_is_found(spec, extra, effect):
    logs = [synth.shaker(spec, {**DAHL, **extra}, seed=7, start="rest")]
    d = diagnose("dahl", logs)
    assert d.verdict == f"missing: {effect}", [(f.effect, f.delta_bic) for f in d.tested]
    assert d.top.rmse_after <= 0.5 * d.top.rmse_before


def _replicates(scatter=(0.03, -0.03, 0.0), seed=10):
    logs = []
    for i, e in enumerate(scatter):
        p = {**VISCOUS_TRUTH, "mu_c": VISCOUS_TRUTH["mu_c"] * (1 + e)}
        p["mu_s"] = VISCOUS_TRUTH["mu_s"] * (1 + e)
        meta = {"steel": "G105", "fluid": "OBM", "rock": "shale", "replicate": i + 1}
        logs += tri("stribeck+viscous", p, seed=seed + i, meta=meta, duration=30.0)
    return logs


def test_replicate_scatter_is_a_nuisance_and_the_shared_viscous_term_is_found():
    """±3 % level scatter between three replicates hides a shared viscous term unless the
    scatter is modelled: one level per log, kept while the candidates are tested."""
    from aotfit.identify import fit

    logs = _replicates()
    d = diagnose("stribeck", logs)
    assert [f.effect for f in d.nuisance] == ["replicate"]
    assert "friction levels differ (+2.9 %, -2.9 %, +0.0 %" in d.nuisance[0].evidence
    assert d.verdict == "missing: viscous", [(f.effect, f.delta_bic) for f in d.tested]
    assert d.suggested_model == "stribeck+replicate+viscous"
    refit = fit(d.suggested_model, logs, seed=1)  # what a user who follows the advice gets
    assert refit.metrics["rmse"] <= 0.5 * d.metrics["rmse"]
    assert refit.params["c_v"].value == pytest.approx(VISCOUS_TRUTH["c_v"], rel=0.1)
    devs = [refit.params[f"rep_{g}"].value for g in (1, 2, 3)]
    assert devs == pytest.approx([0.03, -0.03, 0.0], abs=0.005)
    assert refit.params["rep_3"].vary is False and refit.params["rep_3"].stderr is not None
    # without the nuisance, the same logs hide viscous behind the scatter (CV on whole logs)
    plain = cv_rmse("stribeck+viscous", prepare(logs))
    assert plain > 0.9 * cv_rmse("stribeck", prepare(logs))


def test_explain_from_coulomb_reaches_stribeck_plus_viscous():
    logs = tri("stribeck+viscous", VISCOUS_TRUTH, seed=3)
    ex = explain("coulomb", logs, max_steps=4)
    final = parse_spec(ex.final_model)
    assert ex.verdict == "adequate"
    assert final.has("stribeck") and final.has("viscous")
    rmse = [s.rmse for s in ex.steps]
    assert rmse == sorted(rmse, reverse=True)
    assert [s.added for s in ex.steps][1:] == ["stribeck", "viscous"]
    assert set(ex.to_dict()) == {"steps", "final_model", "verdict"}


# ---------------------------------------------------------------------------- building blocks
def test_folds_hold_out_whole_blocks():
    data = prepare(tri("stribeck", STRIBECK))
    fs = folds(data)
    assert len(fs) == 5
    assert np.all(np.sum(fs, axis=0) == 1)  # every sample held out exactly once
    for held in fs:
        for b in np.unique(data.block[held]):
            assert np.all(held[data.block == b])


def test_cv_rmse_of_the_true_model_is_near_the_noise():
    logs = tri("stribeck", STRIBECK)
    data = prepare(logs)
    cv = cv_rmse("stribeck", data)
    in_sample = math.sqrt(
        np.mean((data.y - parse_spec("stribeck").evaluate(STRIBECK, data.series)) ** 2)
    )
    assert in_sample * 0.95 < cv < in_sample * 1.2
    assert cv_rmse("coulomb", data) > 5 * cv


def test_candidates_follow_the_rules():
    data = prepare(tri("stribeck", STRIBECK))
    c = dict(candidates("coulomb", data))
    assert c["stribeck"] is None and c["viscous"] is None and c["drift"] is None
    assert "load" in c["load_exponent"]
    # 20 Hz tribometer: few samples per reversal, but the position column carries the slip,
    # so pre-sliding is tested and the refit decides (no sampling rule)
    assert c["dahl"] is None and c["lugre"] is None
    assert "one log" in c["replicate"]
    c = dict(candidates("stribeck", data))
    assert "stribeck" not in c and "coulomb" in c and c["coulomb"] is not None
    shaker = prepare([synth.shaker("dahl", DAHL)])
    c = dict(candidates("dahl", shaker))
    assert c["lugre"] is not None and "dahl" not in c
    assert dict(candidates("coulomb", shaker))["dahl"] is None
    stages = prepare(tri("stribeck", STRIBECK), stages=True)
    c = dict(candidates("stribeck", stages))
    assert c["rate_state"] is not None and c["viscous"] is None
    series = prepare(load_series())
    c = dict(candidates("stribeck", series))
    assert c["load_exponent"] is None
    assert "normal loads differ" in c["replicate"]  # a load series is no replicate set
    assert "dahl" in dict(candidates("stribeck", stages)) and "steady" in c_dahl(stages)


def c_dahl(data):
    return dict(candidates("stribeck", data))["dahl"]


def test_compare_ranks_by_bic_and_reports_cv():
    logs = tri("stribeck+viscous", VISCOUS_TRUTH)
    cmp_ = compare(["coulomb", "stribeck", "stribeck+viscous", "viscous+stribeck"], logs)
    assert [m.model for m in cmp_.models] == ["coulomb", "stribeck", "stribeck+viscous"]
    assert cmp_.best == "stribeck+viscous"
    doc = json.loads(json.dumps(cmp_.to_dict()))
    assert set(doc) == {"models", "best"}
    m = doc["models"][0]
    assert set(m) == {"model", "k", "metrics", "params", "warnings"}
    assert set(m["metrics"]) == {"rmse", "nrmse", "aic", "bic", "cv_rmse"}
    cvs = [m.metrics["cv_rmse"] for m in cmp_.models]
    assert cvs[0] > cvs[1] > cvs[2]


@pytest.fixture
def user_term(request):
    """Register the example user term for one test and remove it afterwards."""
    from pathlib import Path

    path = Path(request.config.rootpath) / "examples" / "sqrt_viscous_term.py"
    terms = load_user_terms(path)
    yield terms[0]
    from aotfit.models import registry as base

    for t in terms:
        REGISTRY.pop(t.name, None)
        if t.name in base._ORDER:
            base._ORDER.remove(t.name)


def test_diagnose_considers_user_terms(user_term):
    # 12·√(6e-3) = 0.93 N at 6 mm/s (9 % of the level), on a Stribeck curve flat above 2 mm/s
    truth = {**STRIBECK, "v_s": 5e-4, "c_h": 12.0}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        logs = tri("stribeck+sqrt_viscous", truth)
    d = diagnose("stribeck", logs)
    assert user_term.name in [f.effect for f in d.tested]
    assert d.verdict == "missing: sqrt_viscous", [(f.effect, f.delta_bic) for f in d.tested]
    assert "accounts for" in d.top.evidence
    assert d.top.cv_rmse_after < 0.6 * d.top.cv_rmse_before


def test_walkthrough_example_runs(tmp_path, request):
    """examples/diagnose_walkthrough.py: coulomb -> stribeck -> stribeck+viscous."""
    import runpy
    from pathlib import Path

    from aotfit.models import registry as base

    path = Path(request.config.rootpath) / "examples" / "diagnose_walkthrough.py"
    mod = runpy.run_path(str(path))
    try:
        verdicts = mod["main"](tmp_path / "out")
    finally:
        for name in ("sqrt_viscous",):
            REGISTRY.pop(name, None)
            if name in base._ORDER:
                base._ORDER.remove(name)
    assert verdicts["coulomb"] == "missing: stribeck"
    assert verdicts["stribeck"] == "missing: viscous"
    assert verdicts["stribeck+viscous"] == "adequate"
    assert verdicts["explain"] == "stribeck+viscous"
    assert (tmp_path / "out" / "explain.html").exists()


def test_damper_log_with_force_and_displacement_only_finds_presliding(tmp_path):
    """A band-brake friction damper: no load cell, no velocity channel, Dahl hysteresis.

    The file holds time, displacement and friction force only. The reader derives the
    velocity, nothing invents a normal force: the fit is of force levels (mu_c in N),
    and diagnosing Coulomb finds the pre-sliding hysteresis.
    """
    from aotfit.identify import fit
    from aotfit.logs import read_log

    truth = dict(mu_c=0.3, sigma0=1.2e5, alpha=1.0)  # at 40 N: a 12 N level, 100 µm
    log = synth.shaker(
        "dahl", truth, seed=5, start="rest", normal_column=False, amplitude=4e-4, frequency=6.0
    )
    path = tmp_path / "damper.csv"
    rows = np.column_stack([log.t, log.x * 1e3, log.friction])
    header = "time [s],displacement [mm],friction_force [N]"
    np.savetxt(path, rows, delimiter=",", header=header, comments="", fmt="%.9g")
    read = read_log(path, kind="shaker")
    assert read.normal is None and read.velocity_derived

    res = fit("dahl", [read], seed=0)
    assert res.level_kind == "force"
    assert res.params["mu_c"].unit == "N"
    assert res.params["mu_c"].value == pytest.approx(0.3 * 40.0, rel=0.03)
    assert res.params["sigma0"].value == pytest.approx(1.2e5, rel=0.05)
    assert any("no normal force" in w for w in res.warnings)

    d = diagnose("coulomb", [read])
    assert d.top is not None and d.top.effect in ("dahl", "lugre"), d.verdict
    assert d.top.rmse_after <= 0.2 * d.top.rmse_before
