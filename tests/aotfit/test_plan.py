"""aotfit.plan: Fisher information, the design search, the command, and the plan tested by
simulation (a log made to the plan, with a known c_v, fitted with the bundled logs)."""

from __future__ import annotations

import json
import shlex
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from aotfit import synth
from aotfit.cli import main
from aotfit.data import prepare
from aotfit.identify import fit
from aotfit.logs import read_logs
from aotfit.plan import plan, plan_command
from aotfit.plan import information as fi
from aotfit.plan.check import simulate
from aotfit.plan.flags import SHARE_TOL, extrapolation
from aotfit.plan.search import Candidates, choose

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))
import plan_simulation as ps  # noqa: E402

LOGS = sorted(str(p) for p in (ROOT / "datasets/logs/tribometer").glob("G105_OBM_shale_r*.csv"))
MODEL = "stribeck+viscous"
FIELD = 0.3  # m/s


@pytest.fixture(scope="module")
def bundled():
    logs = read_logs(LOGS)
    result = fit(MODEL, logs, seed=0)
    return logs, result, plan(MODEL, logs, FIELD, result=result)


# --------------------------------------------------------------------------- building blocks
def test_stage_velocity_is_the_synthetic_tribometers():
    log = synth.tribometer(
        "coulomb",
        {"mu_c": 0.2},
        velocities_mm_s=(1.0, 4.0),
        stage_duration=5.0,
        rate=50.0,
        stroke=(2e-3, 6e-3),
        noise=0.0,
    )
    for i, (vmm, stroke) in enumerate(((1.0, 2e-3), (4.0, 6e-3))):
        tau = np.arange(250) / 50.0
        got = log.v[log.stage == i + 1]
        assert np.allclose(got, synth.stage_velocity(vmm * 1e-3, tau, stroke, 0.1), rtol=1e-5)


def test_information_reproduces_the_fits_standard_errors(bundled):
    """I_now inverted gives the stderr aotfit fit reports (value coordinates, same noise)."""
    logs, result, _ = bundled
    data = prepare(logs)
    from aotfit.identify.space import SearchSpace
    from aotfit.models import parse_spec

    m = parse_spec(MODEL)
    space = SearchSpace(m, data)
    x = m.vector(result.values)
    h = fi.steps(x, space.lower, space.upper, space.box_hi - space.box_lo)
    J = fi.jacobian(m, x, data.series, h, space.lower, space.upper)
    rho = result.options["residual_lag1_autocorrelation"]
    info, sigma = fi.current_information(J, result.residuals, data.w, m.k, rho)
    se = fi.stderr_from(info, np.abs(x))
    fitted = np.array([result.params[n].stderr for n in m.names])
    assert np.allclose(se, fitted, rtol=0.02), (se, fitted)
    assert sigma == pytest.approx(result.metrics["rmse"], rel=1e-3)


def test_within_log_noise_and_level_scatter_match_the_bundled_truth(bundled):
    """σ_w is the logs' sensor noise (0.5 % of the RMS force), not the level scatter."""
    logs, _, pl = bundled
    rms = np.sqrt(np.mean(np.concatenate([lg.friction for lg in logs]) ** 2))
    assert pl.noise["sigma_within"] == pytest.approx(0.005 * rms, rel=0.25)
    assert pl.noise["sigma"] > 1.8 * pl.noise["sigma_within"]
    truth = json.loads((ROOT / "datasets/logs/truth.json").read_text())
    mu = [r["truth"]["mu_c"] for r in truth if r["file"].startswith("tribometer/G105_OBM_shale")]
    assert pl.noise["level_scatter"] == pytest.approx(np.std(mu, ddof=1) / np.mean(mu), rel=0.35)


def test_choose_takes_the_cheapest_design_then_the_smallest_error():
    rel = np.array([[[0.5], [0.1]], [[0.15], [0.05]], [[0.3], [0.01]]])  # 3 sets × 2 lengths
    cost = np.array([[10.0, 20.0], [20.0, 40.0], [20.0, 40.0]])
    cand = Candidates((0.01, 0.1, 0.3), (10.0, 20.0), [(0,), (0, 1), (0, 2)], rel, cost)
    c = choose(cand, 0, 0.2, None)  # two designs of 20 s meet 0.2: the one of 0.1 wins
    assert (c.speeds, c.stage_s, c.rel_expected) == ((0.01,), 20.0, 0.1)
    c = choose(cand, 0, 0.2, must_reach=0.3)
    assert (c.speeds, c.stage_s) == ((0.01, 0.3), 20.0)
    c = choose(cand, 0, 0.001, None)
    assert c.speeds is None and c.best_rel == 0.01


def test_extrapolation_follows_aotsims_rule(bundled):
    from aotsim.field.flags import SHARE_TOL as AOTSIM_TOL

    assert SHARE_TOL == AOTSIM_TOL
    _, result, pl = bundled
    from aotfit.models import parse_spec

    m = parse_spec(MODEL)
    x = m.vector(result.values)
    v = result.values
    got = extrapolation(m, x, FIELD, 0.006, 40.0, 6e-7, 40.0)
    expect = v["c_v"] * FIELD / (v["mu_c"] * 40.0 + v["c_v"] * FIELD)
    assert got["c_v"] == pytest.approx(expect, rel=1e-3)
    assert "v_s" not in got  # the Stribeck drop beyond 6 mm/s is 0.3 %: not extrapolated
    assert extrapolation(m, x, 0.005, 0.006, 40.0, 6e-7, 40.0) == {}  # inside the range


# --------------------------------------------------------------------------- the plan
def test_bundled_plan_names_c_v_and_a_test_that_pins_it(bundled):
    _, result, pl = bundled
    names = [p.name for p in pl.params]
    assert names == ["c_v"]  # mu_c, mu_s, v_s, delta are identified and not extrapolated
    (cv,) = pl.params
    assert cv.unidentified and cv.extrapolated
    assert cv.rel_stderr_now == pytest.approx(result.params["c_v"].stderr / result.values["c_v"])
    assert cv.rel_stderr_now > 0.2
    d = cv.plan
    assert d is not None and d.rel_stderr_expected <= 0.2
    assert max(d.speeds) == pytest.approx(FIELD) and d.covers_field_speed
    assert len(d.speeds) >= 2  # one stage cannot tell c_v from the new specimen's level
    doc = pl.to_dict()
    entry = doc["params"][0]
    assert set(entry) >= {"name", "rel_stderr_now", "plan"}
    assert set(entry["plan"]) >= {"speeds_mm_s", "stage_s", "rel_stderr_expected"}
    assert entry["plan"]["speeds_mm_s"][-1] == 300.0
    json.dumps(doc, allow_nan=False)


def test_one_stage_cannot_pin_c_v_and_says_so(bundled):
    logs, result, _ = bundled
    pl = plan(MODEL, logs, FIELD, result=result, max_stages=1)
    (cv,) = pl.params
    assert cv.plan is None
    assert "no test of at most 1 stages" in cv.reason and "the best reaches" in cv.reason
    assert pl.to_dict()["params"][0]["plan"] is None


def test_a_slower_rig_needs_a_longer_test(bundled):
    logs, result, pl = bundled
    slow = plan(MODEL, logs, FIELD, result=result, max_speed=0.01, target=0.05)
    d = slow.params[0].plan
    assert d is not None and max(d.speeds) == pytest.approx(0.01)
    assert not d.covers_field_speed and any("extrapolation" in n for n in d.notes)
    assert d.test_s > pl.params[0].plan.test_s
    assert 0.02 < d.rel_stderr_expected <= 0.05


def test_plan_tables(bundled):
    _, _, pl = bundled
    df = pl.to_pandas()
    assert list(df["param"]) == ["c_v"] and "speeds [mm/s]" in df.columns
    assert "<table" in pl._repr_html_()


# --------------------------------------------------------------------------- command line
def test_plan_command_is_a_valid_command_line(bundled):
    line = plan_command(LOGS, MODEL, FIELD)
    assert line.startswith("aotfit plan ") and "--field-speed '300 mm/s'" in line
    args = shlex.split(line)[1:]
    res = CliRunner().invoke(main, args + ["--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    _, _, pl = bundled
    assert doc["params"][0]["name"] == "c_v"
    assert doc["params"][0]["plan"] == pl.to_dict()["params"][0]["plan"]


@pytest.mark.parametrize(
    "extra, words",
    [
        (["--field-speed", "300 N"], "--field-speed: expected a unit of velocity"),
        (["--field-speed", "300"], "--field-speed: expected a number with its unit"),
        (["--field-speed", "300 mm/s", "--target", "-1"], "target"),
        (["--field-speed", "300 mm/s", "--max-speed", "0 mm/s"], "--max-speed"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(extra, words):
    res = CliRunner().invoke(main, ["plan", LOGS[0], "--model", MODEL] + extra)
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0] and "Traceback" not in res.output


def test_missing_log_is_one_line_and_exit_2():
    res = CliRunner().invoke(main, ["plan", "nope.csv", "--model", MODEL, "--field-speed", "1 m/s"])
    assert res.exit_code == 2 and len(res.stderr.strip().splitlines()) == 1


# --------------------------------------------------------------------------- by simulation
@pytest.mark.slow
def test_a_log_made_to_the_plan_recovers_c_v(bundled):
    """The bundled logs' truth (c_v = 20 N·s/m), three planned logs, each fitted together
    with the bundled logs: c_v within the target with stribeck+viscous; with the new log's
    level fitted too (+replicate, the plan's assumption) the errors are those predicted."""
    logs, _, pl = bundled
    truth = ps.bundled_truth()
    expected = pl.params[0].plan.rel_stderr_expected
    plain = simulate(pl, logs, truth, "c_v", seeds=(0, 1, 2))
    assert all(t.rel_error <= 0.2 for t in plain), [t.rel_error for t in plain]
    rep = simulate(pl, logs, truth, "c_v", seeds=(0, 1, 2), model=MODEL + "+replicate")
    assert all(t.rel_error <= 4 * expected for t in rep), [t.rel_error for t in rep]
    assert all(0.5 < t.rel_stderr_fit / expected < 2 for t in rep)


@pytest.mark.slow
def test_plans_hold_for_other_c_v_truths():
    """Logs made like the bundled ones from other c_v truths: plan, planned log, fit."""
    truth = ps.bundled_truth()
    for i, c_v in enumerate((7.0, 45.0)):
        tr = dict(truth, c_v=c_v)
        logs = ps.replicate_logs(tr, seed=40 + i)
        pl = plan(MODEL, logs, FIELD)
        (cv,) = [p for p in pl.params if p.name == "c_v"]
        assert cv.plan is not None
        trials = simulate(pl, logs, tr, "c_v", seeds=(0, 1))
        assert all(t.rel_error <= 0.2 for t in trials), (c_v, [t.rel_error for t in trials])


@pytest.mark.slow
def test_a_plan_near_its_target_holds_as_predicted(bundled):
    """A 10 mm/s rig and a 5 % target: the plan sits near the target, and the planned logs
    (level fitted) scatter about as the Fisher information predicts."""
    logs, result, _ = bundled
    pl = plan(MODEL, logs, FIELD, result=result, max_speed=0.01, target=0.05)
    d = pl.params[0].plan
    trials = simulate(
        pl, logs, ps.bundled_truth(), "c_v", seeds=range(4), model=MODEL + "+replicate"
    )
    z = np.array([t.rel_error for t in trials]) / d.rel_stderr_expected
    assert np.sqrt(np.mean(z**2)) < 2.0, z
    assert all(0.5 < t.rel_stderr_fit / d.rel_stderr_expected < 2 for t in trials)


def test_an_identified_but_extrapolated_term_is_measured_at_speed():
    """WBM c_v is identified at low speed (rel se 0.10) but half the friction at 300 mm/s:
    the plan still asks for a test that measures it there, which one stage cannot do."""
    logs = read_logs(
        sorted(str(p) for p in (ROOT / "datasets/logs/tribometer").glob("G105_WBM_shale_r*.csv"))
    )
    pl = plan(MODEL, logs, FIELD)
    (cv,) = pl.params
    assert cv.extrapolated and not cv.unidentified
    assert len(cv.plan.speeds) >= 2 and max(cv.plan.speeds) == pytest.approx(FIELD)
    assert cv.plan.rel_stderr_expected < cv.rel_stderr_now / 10


def test_a_term_the_logs_cannot_tell_from_zero_is_sized_to_its_fitted_value():
    """A truth without c_v: the fit puts c_v at its lower bound 0 (1.7 N·s/m, rel se 24);
    the plan says the logs cannot tell it from 0 and sizes the test to the fitted value."""
    logs = ps.replicate_logs(dict(ps.bundled_truth(), c_v=0.0), seed=3)
    (cv,) = plan(MODEL, logs, FIELD).params
    assert cv.unidentified and any("at its lower bound 0" in w for w in cv.why)
    assert any("cannot tell c_v from 0" in w for w in cv.why)
    assert cv.plan is not None and cv.plan.rel_stderr_expected <= 0.2


def test_plan_command_for_an_exported_set_adds_the_untested_term():
    from aotfit.plan import plan_command_for_set

    sets = json.loads((ROOT / "tests/aotsim/data/diagnosed_fits.json").read_text())["sets"]
    pset = next(s for s in sets if s["combo"] == "G105/OBM/shale")
    line = plan_command_for_set(pset, 0.3, add_terms=["viscous"])
    args = shlex.split(line)
    assert args[:2] == ["aotfit", "plan"]
    assert args[2:5] == [f"datasets/logs/tribometer/G105_OBM_shale_r{i}.csv" for i in (1, 2, 3)]
    assert args[args.index("--model") + 1] == "stribeck+viscous"
    assert args[args.index("--field-speed") + 1] == "300 mm/s"
    with pytest.raises(ValueError, match="no log paths"):
        plan_command_for_set({"model": "stribeck"}, 0.3)


def test_the_docs_example_is_todays_output():
    """docs/plan.md shows the bundled example's text output as the command prints it."""
    res = CliRunner().invoke(main, ["plan", *LOGS, "--model", MODEL, "--field-speed", "300 mm/s"])
    assert res.exit_code == 0, res.output
    doc = (ROOT / "docs/plan.md").read_text(encoding="utf-8")
    missing = [line for line in res.stdout.splitlines() if line not in doc]
    assert not missing, "docs/plan.md's example is stale:\n" + "\n".join(missing)
