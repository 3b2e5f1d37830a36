"""Field answers: extrapolation and identification flags, competing fits, the model-form band."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from aotsim.field.band import UPPER_95, band_cases, detection_limit, held_law
from aotsim.case import load_case
from aotsim.cli.common import parse_sets
from aotsim.field.flags import extrapolated, fitted_range, level_at, unidentified
from aotsim.case.friction import from_parameter_set
from aotsim.field.psets import competing_fits, undetected_fits

HERE = Path(__file__).parent
ROOT = HERE.parents[1]
SHORT = HERE / "data" / "short.toml"
JHW = ROOT / "datasets" / "wells" / "jhw-x.toml"
SHAKER = HERE / "data" / "shaker_stribeck_dahl.json"


def _tribometer_set(**extra):
    s = {
        "combo": "G105/OBM/shale",
        "model": "stribeck+viscous",
        "params": {
            "mu_c": {"value": 0.21, "stderr": 0.001},
            "mu_s": {"value": 0.294, "stderr": 0.002},
            "v_s": {"value": 1.2e-3, "stderr": 1e-4},
            "delta": {"value": 1.0, "stderr": 0.05},
            "c_v": {"value": 20.0, "stderr": 0.5},
        },
        "constants": {"n_ref": 40.0, "v_max": 6e-3},
        "target": "force",
    }
    return s | extra


def _cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "aotsim.cli", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=900,
    )


def test_fitted_range_from_constants_or_the_rig_metadata():
    assert fitted_range(_tribometer_set()).v_max == 6e-3
    shaker = json.loads(SHAKER.read_text())["sets"][0]
    fr = fitted_range(shaker)
    assert fr.v_max == pytest.approx(2 * 3.141592653589793 * 10.0 * 2e-4)  # 2π f A
    assert "rig metadata" in fr.source
    bare = _tribometer_set(constants={"n_ref": 40.0})
    assert fitted_range(bare).v_max is None and fitted_range(None).source == "unknown"


def test_viscous_term_extrapolated_to_the_wall_is_flagged():
    """c_v fitted to 6 mm/s, used at 150 mm/s: flagged with its share; Stribeck's decay is not."""
    pset = _tribometer_set()
    wf = from_parameter_set(pset)
    flags = extrapolated(wf, fitted_range(pset), 0.15)
    assert [f["param"] for f in flags] == ["c_v"], flags
    f = flags[0]
    assert f["fitted_up_to"] == 6e-3 and f["used_up_to"] == 0.15 and f["unit"] == "m/s"
    visc = wf.c_v_per_n * 0.15
    assert f["share"] == pytest.approx(visc / (float(level_at(wf, 0.15)) + visc))
    assert extrapolated(wf, fitted_range(pset), 5e-3) == []  # inside the fitted range


def test_the_reviews_shaker_fit_names_mu_c_v_s_delta_as_unidentified():
    pset = json.loads(SHAKER.read_text())["sets"][0]
    wf = from_parameter_set(pset)
    flags = unidentified(pset, wf, 0.15)
    names = {f["param"]: f["reason"] for f in flags}
    assert set(names) == {"mu_c", "v_s", "delta"}, names
    assert "lower bound" in names["mu_c"] and "upper bound" in names["delta"]
    assert "exceeds its value" in names["v_s"]
    # a well identified set: nothing; bare numbers (no stderr field): the bounds only
    good = _tribometer_set()
    assert unidentified(good, from_parameter_set(good), 0.15) == []
    bare = _tribometer_set(params={k: v["value"] for k, v in good["params"].items()})
    assert unidentified(bare, from_parameter_set(bare), 0.15) == []
    bare["params"]["v_s"] = 0.1  # at its upper bound, where it moves the wall's friction
    assert [u["param"] for u in unidentified(bare, from_parameter_set(bare), 0.15)] == ["v_s"]


def test_competing_fits_are_the_same_data_within_delta_bic_10():
    logs = [{"sha256": "a"}, {"sha256": "b"}]

    def fit(fid, model, bic, logs=logs):
        return {
            "model": model,
            "target": "force",
            "metrics": {"bic": bic},
            "provenance": {"fit_id": fid, "created_at": f"2025-01-0{fid}", "logs": logs},
        }

    chosen = fit(1, "stribeck", -1000.0)
    group = [
        chosen,
        fit(2, "stribeck+viscous", -1006.0),
        fit(3, "stribeck+dahl", -994.0),  # 11 above the best (fit 5): out
        fit(4, "coulomb", -1003.0, logs=[{"sha256": "c"}]),  # other data: out
        fit(5, "stribeck+viscous", -1005.0),  # a later fit of the same model wins
    ]
    got = competing_fits(group, chosen)
    assert [(g["set"]["provenance"]["fit_id"], round(g["delta_bic"], 1)) for g in got] == [(5, 0.0)]


def test_band_cases_name_each_alternative():
    case = load_case(SHORT)
    pset = _tribometer_set()
    wf = from_parameter_set(pset)
    ext = extrapolated(wf, fitted_range(pset), 0.15)
    shaker = json.loads(SHAKER.read_text())["sets"][0]
    comp = [{"set": shaker | {"combo": "G105/OBM/shale"}, "delta_bic": 4.0}]
    cases, notes = band_cases(case, wf, extrapolated=ext, v_top=6e-3, competing=comp)
    kinds = [c.kind for c in cases]
    assert kinds == ["excitation", "extrapolated", "competing", "tool", "tool", "placement"], kinds
    assert cases[0].overrides == {"oscillator.excitation": "study"}
    assert cases[1].friction.c_v_per_n == 0.0 and "viscous" not in cases[1].friction.model
    # the case's 5e6 N/m spring is assumed: the band runs a soft and the study's stiff one
    assert [c.overrides for c in cases[3:5]] == [
        {"oscillator.stiffness": 2e6},
        {"oscillator.stiffness": 1e8, "oscillator.excitation": "study"},  # not a shorted pair
    ]
    study = case.replace({"oscillator.excitation": "study"})
    assert [c.overrides for c in band_cases(study, wf)[0] if c.kind == "tool"] == [
        {"oscillator.stiffness": 2e6},
        {"oscillator.stiffness": 1e8},
    ]
    assert cases[5].overrides == {"oscillator.distance_from_bit": 200.0}  # 0 m is no placement
    known = case.replace({"oscillator.tool_data": "known"})
    assert "tool" not in [c.kind for c in band_cases(known, wf)[0]]
    held = held_law(from_parameter_set(shaker), 0.0126)
    assert held.model == "coulomb+dahl" and held.mu_c == held.mu_s
    assert held.mu_c == pytest.approx(float(level_at(from_parameter_set(shaker), 0.0126)))


def _fit(fid, model, params, logs=({"sha256": "a"}, {"sha256": "b"}), bic=-1000.0):
    return {
        "combo": "G105/OBM/shale",
        "model": model,
        "target": "force",
        "params": params,
        "constants": {"n_ref": 40.0, "v_max": 6e-3},
        "metrics": {"bic": bic},
        "provenance": {"fit_id": fid, "created_at": f"2025-01-0{fid}", "logs": list(logs)},
    }


def test_undetected_fits_are_the_chosen_model_plus_one_term():
    level = {k: v for k, v in _tribometer_set()["params"].items() if k != "c_v"}
    chosen = _fit(3, "stribeck", level)
    refit = _fit(2, "stribeck+viscous", _tribometer_set()["params"], bic=-996.0)
    group = [
        _fit(1, "stribeck+viscous", _tribometer_set()["params"]),  # an older refit: replaced
        refit,
        _fit(4, "stribeck+viscous+dahl", level),  # two terms more: not a refit of this one
        _fit(5, "stribeck+viscous", level, logs=[{"sha256": "c"}]),  # other data
        _fit(6, "coulomb", {"mu_c": {"value": 0.2}}),  # fewer terms
        chosen,
    ]
    got = undetected_fits(group, chosen)
    assert [(g["term"], g["set"]["provenance"]["fit_id"]) for g in got] == [("viscous", 2)]
    assert undetected_fits(group, _fit(7, "stribeck", level, logs=[])) == []
    # the diagnosis refits with its nuisance terms kept: replicate never reaches the wall
    joint = _fit(8, "stribeck+replicate+viscous", _tribometer_set()["params"])
    got = undetected_fits([chosen, joint], chosen)
    assert [(g["term"], g["set"]["provenance"]["fit_id"]) for g in got] == [("viscous", 8)]


def test_undetected_viscous_runs_at_its_detection_limit():
    """c_v = 20 ± 0.5 N·s/m not counted: the band runs ĉ_v + 1.645 σ, named as such."""
    case = load_case(SHORT)
    level = {k: v for k, v in _tribometer_set()["params"].items() if k != "c_v"}
    chosen = _fit(3, "stribeck", level)
    wf = from_parameter_set(chosen)
    refit = _fit(2, "stribeck+viscous", _tribometer_set()["params"])
    limit, at_limit = detection_limit(refit, "c_v")
    assert limit == pytest.approx(20.0 + 1.6448536269514722 * 0.5) and UPPER_95 > 1.64
    assert refit["params"]["c_v"]["value"] == 20.0  # the refit itself is left as it was
    cases, notes = band_cases(case, wf, undetected=[{"term": "viscous", "set": refit}])
    (u,) = [c for c in cases if c.kind == "undetected"]
    assert u.name.startswith("c_v at the detection limit of the lab logs (<= 20.8 ")
    assert "up to 6 mm/s" in u.name
    assert u.friction.c_v_per_n == pytest.approx(from_parameter_set(at_limit).c_v_per_n, rel=1e-12)
    assert u.friction.c_v_per_n == pytest.approx(
        from_parameter_set(refit).c_v_per_n * limit / 20.0, rel=1e-12
    )
    # no finite stderr: the limit is not defined, and the band says so
    bare = _fit(2, "stribeck+viscous", {**level, "c_v": {"value": 20.0, "stderr": None}})
    cases, notes = band_cases(case, wf, undetected=[{"term": "viscous", "set": bare}])
    assert "undetected" not in [c.kind for c in cases]
    assert any("detection limit is not defined" in n for n in notes), notes


def test_plan_notes_say_what_a_flagged_term_spans_and_how_to_pin_it():
    from aotsim.field.answer import plan_notes

    level = {k: v for k, v in _tribometer_set()["params"].items() if k != "c_v"}
    pset = _fit(3, "stribeck", level, logs=[{"sha256": "a", "path": "logs/r1.csv"},
                                             {"sha256": "b", "path": "logs/r2.csv"}])  # fmt: skip
    band = {
        "low_N": 60e3, "high_N": 112e3, "nominal_N": 110e3,
        "cases": [
            {"name": "excitation study", "kind": "excitation", "delta_wob_N": 100e3},
            {"name": "c_v at the detection limit of the lab logs (<= 31 N*s/m ...)",
             "kind": "undetected", "delta_wob_N": 60e3},
            {"name": "tool 400 m from the bit", "kind": "placement", "delta_wob_N": 112e3},
        ],
    }  # fmt: skip
    flags = {"extrapolated": [], "unidentified": []}
    (line,) = plan_notes(pset, flags, band, 0.3)
    assert line.startswith("c_v: moves ΔWOB by up to 50.0 kN of the band (60.0–112.0 kN; c_v at")
    assert line.endswith(
        "aotfit plan logs/r1.csv logs/r2.csv --model stribeck+viscous --field-speed '300 mm/s'"
    )
    assert plan_notes(pset, flags, {**band, "cases": band["cases"][::2]}, 0.3) == []
    assert plan_notes(pset, flags, None, 0.3) == []


def test_set_option_parses_like_vary():
    got = parse_sets(
        ["oscillator.frequency=20Hz", "oscillator.excitation=study", "numerics.dt=none"]
    )
    assert got == {
        "oscillator.frequency": 20.0,
        "oscillator.excitation": "study",
        "numerics.dt": None,
    }
    assert parse_sets(["operation.rop=36 m/h"]) == {"operation.rop": pytest.approx(0.01)}
    with pytest.raises(ValueError, match="KEY=VALUE"):
        parse_sets(["oscillator.frequency"])


def test_run_reports_flags_and_band_json(tmp_path):
    """aotsim run: the band with named cases spans the nominal; --set reaches the case."""
    f = tmp_path / "sets.json"
    f.write_text(json.dumps({"format": "aotkit-parameter-sets", "sets": [_tribometer_set()]}))
    r = _cli("run", SHORT, "--params", f, "--set", "oscillator.frequency=18Hz", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    band = out["band"]
    names = [c["name"] for c in band["cases"]]
    assert names[0] == "excitation study" and any(n.startswith("without c_v") for n in names)
    assert band["low_N"] <= out["delta_wob_N"] <= band["high_N"]
    assert band["low_N"] < band["high_N"]
    # two of the cases, run directly: short.toml is on the band's 2 m grid, so a case's
    # value is its own run's ΔWOB (no grid offset to add)
    assert band["grid_ds_m"] == 2.0 and band["method"] == "cases on the nominal's grid"
    by_name = {c["name"]: c["delta_wob_N"] for c in band["cases"]}
    for name, extra in (
        ("excitation study", "oscillator.excitation=study"),
        ("tool 200 m from the bit", "oscillator.distance_from_bit=200m"),
    ):
        direct = _cli(
            "run", SHORT, "--params", f, "--set", "oscillator.frequency=18Hz", "--set", extra,
            "--no-band", "--json",
        )  # fmt: skip
        assert direct.returncode == 0, direct.stderr
        want = json.loads(direct.stdout)["delta_wob_N"]
        assert by_name[name] == pytest.approx(want, rel=1e-9, abs=1.0), (name, by_name, want)
        assert abs(by_name[name] - out["delta_wob_N"]) > 100.0  # a case that moves the answer
    assert [e["param"] for e in out["extrapolated"]] == ["c_v"] and out["unidentified"] == []
    assert any("c_v (viscous) is extrapolated" in n for n in out["notes"])
    assert out["tool_balance"]["ok"] is True
    r2 = _cli("run", SHORT, "--params", f, "--no-band", "--set", "bogus.key=1", "--json")
    assert r2.returncode == 2 and "bogus" in r2.stderr


def test_a_band_case_that_cannot_run_is_listed_with_null_and_a_note(monkeypatch):
    """A spring the case's fixed Δt cannot carry: null value, a note, the band from the rest."""
    import aotsim.field.band as band_mod
    from aotsim.cli.common import run_band
    from aotsim.field.answer import flags_for
    from aotsim.solver import problem_from_case

    case = load_case(SHORT).replace({"oscillator.tool_mass": 0.0})
    pb = problem_from_case(case)
    case = case.replace({"numerics.dt": 0.95 * pb.dt_max})  # stable for the case's spring
    monkeypatch.setattr(band_mod, "TOOL_SPRINGS", (1e11,))  # needs a far shorter step
    wf = from_parameter_set(_tribometer_set())
    flags = flags_for(_tribometer_set(), wf, 0.1)
    band, notes = run_band(case, wf, 50e3, flags)
    (tool,) = [c for c in band["cases"] if c["kind"] == "tool"]
    assert tool["delta_wob_N"] is None, tool
    assert any("did not run" in n and "oscillator.stiffness" in n for n in notes), notes
    ran = [c["delta_wob_N"] for c in band["cases"] if c["delta_wob_N"] is not None]
    assert ran and band["low_N"] == min([50e3, *ran]) and band["high_N"] == max([50e3, *ran])


@pytest.mark.slow
def test_shaker_fit_on_jhw_x_names_unidentified_and_its_band_spreads():
    """The review's 229 kN run: flagged, and the law held to 12.6 mm/s is far below."""
    r = _cli(
        "run", JHW, "--params", SHAKER, "--set", "numerics.ds=4m", "--set", "numerics.dt=none",
        "--json",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert {u["param"] for u in out["unidentified"]} == {"mu_c", "v_s", "delta"}
    held = [c for c in out["band"]["cases"] if c["kind"] == "held"]
    assert held and held[0]["delta_wob_N"] < 0.7 * out["delta_wob_N"], out["band"]
    assert out["band"]["high_N"] - out["band"]["low_N"] > 0.3 * out["delta_wob_N"]
