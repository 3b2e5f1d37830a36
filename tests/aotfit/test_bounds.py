"""User bounds (--bound, a profile's [bounds]), verdicts at a bound, curves with a load,
and columns read but not used."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from aotfit import synth
from aotfit.cli import main
from aotfit.data import prepare
from aotfit.diagnose import diagnose, explain
from aotfit.identify import fit
from aotfit.identify.bounds import BoundSpecError, parse_bound, suggest
from aotfit.logs import Log, parse_log_text

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")

WIDE = {"mu_c": (0.001, 4.0)}


@pytest.fixture(scope="module")
def sweep():
    """Elastomer on polymer: μ 1.2 at 3 N, ∝ N^−0.22 towards light loads, 2.8 below 0.064 N."""
    return synth.load_sweep(seed=0, meta={"steel": "PA66", "fluid": "dry", "rock": "NBR"})


def test_a_curve_with_a_normal_force_column_is_fitted_with_its_load(sweep):
    data = prepare([sweep])
    assert data.target == "coefficient" and data.series.per_normal
    np.testing.assert_array_equal(data.series.normal, sweep.columns["normal_force"])
    assert data.unused == ({},)
    # without load_exponent the model is the same μ as with N = 1
    flat = Log.from_arrays("curve", {k: v for k, v in sweep.columns.items() if k != "normal_force"})
    a = fit("coulomb", [sweep], bounds=WIDE)
    b = fit("coulomb", [flat], bounds=WIDE)
    assert a.values["mu_c"] == pytest.approx(b.values["mu_c"], rel=1e-9)
    # with it, μ = mu_c·(N/N_ref)^(β−1): the model predicts the coefficient, not a force
    res = fit("coulomb+load_exponent", [sweep], bounds=WIDE)
    n = sweep.columns["normal_force"]
    expect = res.values["mu_c"] * (n / data.series.n_ref) ** (res.values["beta"] - 1)
    np.testing.assert_allclose(res.residuals + data.y, expect, rtol=1e-12)


def test_load_sweep_names_load_exponent_and_is_not_adequate_at_a_bound(sweep):
    """With the default bounds (μ ≤ 1.5, steel on rock) the level sits at its bound: the
    loop names load_exponent and ends "at a bound", never "adequate"."""
    ex = explain("coulomb", [sweep])
    assert [s.added for s in ex.steps] == [None, "load_exponent"]
    assert not ex.diagnoses[-1].adequate
    assert ex.verdict == (
        "at a bound: mu_c = 1.5 is at its upper bound 1.5 (refit with --bound mu_c=0.001:3)"
    )
    hit = ex.diagnoses[-1].to_dict()["at_bound"]
    assert [(h["param"], h["side"], h["bound"], h["suggestion"]) for h in hit] == [
        ("mu_c", "upper", 1.5, "--bound mu_c=0.001:3")
    ]


def test_load_sweep_with_wide_bounds_is_fitted(sweep):
    d = diagnose("coulomb", [sweep], bounds=WIDE)
    assert d.verdict == "missing: load_exponent"
    top = d.top
    fall = 1.0 - top.rmse_after / top.rmse_before
    assert fall > 0.4  # measured 0.64 (seed 0): the saturation below 0.064 N stays
    assert top.cv_gain > 0.4
    beta = top.fit.params["beta"]
    # a power law through a curve that saturates at light loads: shallower than −0.22
    assert -0.22 < beta.value - 1 < -0.1 and beta.stderr < 0.1 * beta.value
    assert not top.fit.at_bound
    final = explain("coulomb", [sweep], bounds=WIDE)
    assert final.final_model == "coulomb+load_exponent" and final.verdict == "adequate"
    assert 1.5 < final.diagnoses[-1].base.values["mu_c"] < 2.5
    assert final.diagnoses[-1].base.options["bounds"] == {"mu_c": [0.001, 4.0]}


def test_a_constant_load_curve_is_not_tested_for_load_exponent():
    log = synth.load_sweep(loads_N=(0.5, 0.5), n_loads=4, repeats=3, seed=1)
    d = diagnose("coulomb", [log])
    assert ("load_exponent", "the normal load does not vary across or within the logs") in (
        d.skipped
    )
    no_load = synth.curve("stribeck", dict(mu_c=0.3, mu_s=0.4, v_s=1e-3, delta=1.0), seed=0)
    d = diagnose("coulomb", [no_load])
    assert ("load_exponent", "no normal force is known") in d.skipped


@pytest.mark.parametrize(
    "text, target, expect",
    [
        ("mu_c=0.001:4", "force", ("mu_c", 0.001, 4.0)),
        ("v_s = 0.01mm/s : 50 mm/s", "force", ("v_s", 1e-5, 0.05)),
        ("c_v=0:500", "force", ("c_v", 0.0, 500.0)),
        ("c_v=0:2 kN*s/m", "force", ("c_v", 0.0, 2000.0)),
        ("mu_c=0.01:20N", "force_level", ("mu_c", 0.01, 20.0)),
    ],
)
def test_parse_bound(text, target, expect):
    name, lo, hi = parse_bound(text, target)
    assert name == expect[0]
    assert (lo, hi) == pytest.approx(expect[1:], rel=1e-12)


@pytest.mark.parametrize(
    "text, needle",
    [
        ("mu_c", "expected NAME=LOW:HIGH"),
        ("mu_x=0:1", "unknown parameter 'mu_x'; parameters: "),
        ("mu_c=2:1", "expected finite LOW < HIGH, got 2 and 1"),
        ("mu_c=a:1", "expected a number or a number with a unit, got 'a'"),
        ("v_s=1N:2N", "is not a value in m/s"),
        ("v_s=0:1", "v_s is searched on a log scale: expected LOW > 0, got 0"),
    ],
)
def test_bad_bound_is_an_error_naming_the_spec(text, needle):
    with pytest.raises(BoundSpecError) as err:
        parse_bound(text)
    assert needle in str(err.value) and str(err.value).startswith(f"--bound {text!r}: ")


def test_suggestions_widen_the_bound_that_was_hit():
    assert suggest("mu_c", 0.001, 1.5, "upper", False) == "--bound mu_c=0.001:3"
    assert suggest("v_s", 1e-6, 0.1, "upper", True) == "--bound v_s=1e-06:1"
    assert suggest("v_s", 1e-6, 0.1, "lower", True) == "--bound v_s=1e-07:0.1"
    assert suggest("k_asym", -0.5, 0.5, "lower", False) == "--bound k_asym=-1.5:0.5"
    assert suggest("delta", 0.2, 4.0, "upper", False) == "--bound delta=0.2:8"


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory, sweep):
    return str(synth.write(sweep, tmp_path_factory.mktemp("sweep") / "sweep.csv"))


@pytest.mark.parametrize(
    "args",
    [
        ["fit", "--no-db"],
        ["diagnose"],
        ["explain"],
        ["compare", "--model", "coulomb+load_exponent"],
    ],
)
def test_every_fitting_command_takes_bound(sweep_file, args):
    cmd, *rest = args
    base = [cmd, sweep_file, *rest, "--json"]
    if cmd != "explain":
        base += ["--model", "coulomb"]
    r = CliRunner().invoke(main, base + ["--bound", "mu_c=0.001:4"], catch_exceptions=False)
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    if cmd == "fit":
        assert doc["at_bound"] == [] and doc["params"]["mu_c"]["value"] > 1.5
    elif cmd == "compare":
        assert all(m["params"]["mu_c"]["value"] > 1.5 for m in doc["models"])
    elif cmd == "diagnose":
        assert doc["verdict"] == "missing: load_exponent" and doc["at_bound"] == []
    else:
        assert doc["verdict"] == "adequate"
    bad = CliRunner().invoke(main, base + ["--bound", "mu_q=0:1"])
    assert bad.exit_code == 2 and bad.stdout == ""
    assert bad.stderr.startswith("aotfit: error: --bound 'mu_q=0:1': unknown parameter 'mu_q'")
    assert bad.stderr.count("\n") == 1 and "Traceback" not in bad.output


def test_a_profile_gives_bounds_and_bound_wins(sweep_file, tmp_path):
    prof = tmp_path / "elastomer.toml"
    prof.write_text('kind = "curve"\n[bounds]\nmu_c = "0.001:4"\n', encoding="utf-8")
    r = CliRunner().invoke(
        main, ["fit", sweep_file, "--model", "coulomb", "--no-db", "--json", "--profile", str(prof)]
    )
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["at_bound"] == [] and 1.5 < doc["params"]["mu_c"]["value"] < 4
    r = CliRunner().invoke(
        main,
        [
            "fit",
            sweep_file,
            "--model",
            "coulomb",
            "--no-db",
            "--json",
            "--profile",
            str(prof),
            "--bound",
            "mu_c=0.001:1.8",
        ],
    )
    hit = json.loads(r.stdout)["at_bound"]
    assert [(h["param"], h["bound"]) for h in hit] == [("mu_c", 1.8)]
    prof.write_text('kind = "curve"\n[bounds]\nmu_c = "0.001:x"\n', encoding="utf-8")
    args = ["fit", sweep_file, "--model", "coulomb", "--no-db", "--profile", str(prof)]
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 2
    assert f"{prof}: key 'bounds.mu_c'" in r.stderr and r.stderr.count("\n") == 1


TEXT = {
    "curve": "velocity [mm/s],friction_coefficient [-],normal_force [N],temperature [degC]\n"
    "1,0.30,5,20\n2,0.31,5,21\n3,0.32,5,22\n4,0.33,5,22\n",
    "tribometer": "time [s],position [mm],velocity [mm/s],friction_force [N],"
    "friction_coefficient [-],humidity [%]\n"
    + "".join(f"{0.1 * i:.1f},{0.1 * i:.2f},1,{3 + 0.01 * (i % 3):.2f},0.3,40\n" for i in range(30))
    + "",
    "shaker": "time [s],displacement [mm],friction_force [N],normal_force [N],stage [-],fx [V]\n"
    + "".join(
        f"{i / 200:.4f},{0.1 * np.sin(2 * np.pi * i / 20):.6f},"
        f"{3 * np.sign(np.cos(2 * np.pi * i / 20)) or 3:.3f},10,1,0.5\n"
        for i in range(200)
    ),
}
UNUSED = {
    "curve": {"temperature"},  # normal_force is used: the model sees the load
    "tribometer": {"position", "friction_force", "humidity"},  # no load: μ is fitted
    "shaker": {"fx"},
}


@pytest.mark.parametrize("kind", sorted(TEXT))
def test_every_column_read_but_not_used_is_named(kind):
    log = parse_log_text(f"# kind: {kind}\n" + TEXT[kind], f"{kind}.csv")
    res = fit("coulomb", [log], method="lsq")
    named = res.logs[0]["unused_columns"]
    assert set(named) == UNUSED[kind]
    sentence = next(w for w in res.warnings if "read but not used" in w)
    assert sentence.startswith(f"{kind}.csv: column")
    for name in UNUSED[kind]:
        assert f"{name} (" in sentence
