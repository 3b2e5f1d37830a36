"""Tests of the compare / diagnose / explain commands through click's CliRunner."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from aotfit import synth
from aotfit.cli_diagnose import COMMANDS, compare, diagnose, explain
from aotfit.models import all_terms

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")

TRUTH = dict(mu_c=0.25, mu_s=0.35, v_s=5e-4, delta=1.0, c_v=150.0)


@pytest.fixture(scope="module")
def log_path(tmp_path_factory):
    d = tmp_path_factory.mktemp("logs")
    log = synth.tribometer(
        "stribeck+viscous",
        TRUTH,
        velocities_mm_s=(0.1, 0.3, 1.0, 3.0, 6.0),
        stage_duration=30,
        seed=4,
    )
    return str(synth.write(log, d / "tri.csv"))


def run(cmd, args):
    return CliRunner().invoke(cmd, args, catch_exceptions=False)


def test_commands_are_exported():
    assert [c.name for c in COMMANDS] == ["compare", "diagnose", "explain"]


def test_compare_json_is_one_object(log_path):
    r = run(compare, [log_path, "--model", "coulomb", "--model", "stribeck+viscous", "--json"])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["best"] == "stribeck+viscous"
    assert [m["model"] for m in doc["models"]] == ["coulomb", "stribeck+viscous"]
    assert set(doc["models"][1]["metrics"]) == {"rmse", "nrmse", "aic", "bic", "cv_rmse"}


def test_compare_text(log_path):
    r = run(compare, [log_path, "--model", "coulomb", "--model", "stribeck"])
    assert r.exit_code == 0 and "best (lowest BIC): stribeck" in r.stdout


def test_diagnose_text_json_apply_and_report(log_path, tmp_path):
    r = run(diagnose, [log_path, "--model", "stribeck"])
    assert r.exit_code == 0, r.output
    assert "verdict: missing: viscous" in r.stdout
    assert "aotfit fit" in r.stdout and "--model stribeck+viscous" in r.stdout
    rep = tmp_path / "d.html"
    r = run(
        diagnose,
        [
            log_path,
            "--model",
            "stribeck",
            "--json",
            "--apply",
            "--report",
            str(rep),
            "--png-dir",
            str(tmp_path / "png"),
        ],
    )
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["verdict"] == "missing: viscous"
    assert doc["findings"][0]["effect"] == "viscous"
    assert doc["applied"]["model"] == "stribeck+viscous"
    assert rep.read_text().startswith("<!DOCTYPE html>")
    assert (tmp_path / "png" / "time.png").exists()


def test_explain_prints_one_line_per_step(log_path):
    r = run(explain, [log_path, "--model", "coulomb", "--max-steps", "3"])
    assert r.exit_code == 0, r.output
    lines = r.stdout.strip().splitlines()
    assert lines[0].startswith("coulomb:")
    assert lines[1].startswith("stribeck:") and "added stribeck" in lines[1]
    assert lines[2].startswith("stribeck+viscous:") and "added viscous" in lines[2]
    assert lines[-1].startswith("verdict: adequate")
    r = run(explain, [log_path, "--model", "coulomb", "--max-steps", "1", "--json"])
    doc = json.loads(r.stdout)
    assert [s["added"] for s in doc["steps"]] == [None, "stribeck"]
    assert doc["verdict"] == "missing: viscous"


def _text_table(text: str) -> list[dict]:
    """The candidate table as the text prints it, read back into rows."""
    import re

    lines = text.split("candidate effects", 1)[1].split("\nverdict:", 1)[0].splitlines()[1:]
    rows, i = [], 0
    while i < len(lines):
        line = lines[i]
        skipped = re.match(r"^    (\w+)\s+not tested: (.*)$", line)
        if skipped:
            rows.append({"effect": skipped[1], "tested": False, "reason": skipped[2]})
            i += 1
            continue
        tested = re.match(r"^  ([*n ]) (\w+)\s+ΔBIC\s+(\S+)  rmse (\S+)  CV rmse (\S+)", line)
        if not tested:
            i += 1
            continue
        row = {
            "effect": tested[2],
            "tested": True,
            "counted": tested[1] != " ",
            "delta_bic": float(tested[3]),
            "rmse_after": float(tested[4]),
            "cv_rmse_after": None if tested[5] == "—" else float(tested[5]),
            "signature": lines[i + 1].strip(),
            "reason": None,
        }
        i += 2
        if i < len(lines) and lines[i].startswith("      not counted: "):
            row["reason"] = lines[i].split("not counted: ", 1)[1]
            i += 1
        rows.append(row)
    return rows


def test_diagnose_json_carries_the_candidate_table_the_text_prints(log_path):
    """Every candidate, tested or not, with its scores and why it did not count."""
    text = run(diagnose, [log_path, "--model", "coulomb"]).stdout
    doc = json.loads(run(diagnose, [log_path, "--model", "coulomb", "--json"]).stdout)
    table = doc["candidates"]
    keys = {"effect", "tested", "counted", "reason", "delta_bic", "rmse_after"}
    assert all(keys | {"cv_rmse_after", "evidence"} <= set(c) for c in table)
    printed = _text_table(text)
    assert [c["effect"] for c in printed] == [c["effect"] for c in table]
    # every registered term but the model's own, tested or with the reason it was not
    assert sorted(c["effect"] for c in table) == sorted(
        t.name for t in all_terms() if t.name != "coulomb"
    )
    assert {"effect": "replicate", "tested": False, "reason": "one log: no scatter between "
            "replicates"} in printed  # fmt: skip
    for p, c in zip(printed, table):
        assert p["tested"] == c["tested"] and p["reason"] == c["reason"], c["effect"]
        if not c["tested"]:
            assert c["delta_bic"] is None and c["counted"] is False and c["reason"]
            continue
        assert p["counted"] == c["counted"]
        assert p["delta_bic"] == pytest.approx(c["delta_bic"], abs=0.051)
        assert p["rmse_after"] == pytest.approx(c["rmse_after"], rel=6e-4)
        if c["cv_rmse_after"] is None:
            assert p["cv_rmse_after"] is None
        else:
            assert p["cv_rmse_after"] == pytest.approx(c["cv_rmse_after"], rel=6e-4)
        assert p["signature"] in c["evidence"]
        assert (c["reason"] is None) == c["counted"]
    counted = [c["effect"] for c in table if c["counted"]]
    assert counted and counted == [f["effect"] for f in doc["findings"]]
    assert doc["findings"][0]["effect"] == "stribeck"
    # a candidate with ΔBIC above the threshold says so
    weak = [c for c in table if c["tested"] and c["delta_bic"] >= -10]
    assert all(c["reason"].startswith(f"ΔBIC {c['delta_bic']:.1f} is not below -10") for c in weak)


def test_explain_json_steps_carry_their_candidate_tables(log_path):
    doc = json.loads(
        run(explain, [log_path, "--model", "coulomb", "--max-steps", "2", "--json"]).stdout
    )
    steps = doc["steps"]
    assert [s["added"] for s in steps] == [None, "stribeck", "viscous"]
    for before, after in zip(steps, steps[1:]):
        row = next(c for c in before["candidates"] if c["effect"] == after["added"])
        assert row["counted"] and row["evidence"] == after["evidence"]
        assert row["delta_bic"] == after["delta_bic"]
        assert before["verdict"] == f"missing: {after['added']}"
    assert steps[-1]["verdict"] == doc["verdict"] == "adequate"
    assert steps[-1]["candidates"] and not any(c["counted"] for c in steps[-1]["candidates"])


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--model", "stribek"], "unknown term"),
        (["--model", "stribeck+"], "empty term"),
    ],
)
def test_bad_spec_is_one_line_and_exit_2(log_path, args, needle):
    r = CliRunner().invoke(diagnose, [log_path, *args])
    assert r.exit_code == 2
    assert needle in r.stderr and r.stderr.count("\n") == 1
    assert "Traceback" not in r.output and r.stdout == ""


def test_bad_log_is_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("time [s],velocity [m/s]\n0,x\n")
    for cmd, extra in (
        (diagnose, ["--model", "coulomb"]),
        (compare, ["--model", "coulomb"]),
        (explain, []),
    ):
        r = CliRunner().invoke(cmd, [str(bad), *extra, "--json"])
        assert r.exit_code == 2, r.output
        assert r.stderr.startswith("aotfit: error:") and r.stdout == ""
    r = CliRunner().invoke(diagnose, [str(tmp_path / "missing.csv"), "--model", "coulomb"])
    assert r.exit_code == 2 and r.stderr.count("\n") == 1


@pytest.fixture(scope="module")
def short_log(tmp_path_factory):
    log = synth.tribometer(
        "stribeck+viscous", TRUTH, velocities_mm_s=(0.1, 1.0, 6.0), stage_duration=6, seed=5
    )
    return str(synth.write(log, tmp_path_factory.mktemp("short") / "short.csv"))


def test_diagnose_apply_stores_the_refit_in_the_database(short_log, target):
    log_path = short_log
    r = run(diagnose, [log_path, "--model", "stribeck", "--apply", "--db", target, "--json"])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["applied"]["fit_id"] == 1
    from aotfit.db import Database

    with Database(target, create=False) as d:
        (row,) = d.list_fits()
        assert row["model"] == "stribeck+viscous" and row["n_logs"] == 1
    r = CliRunner().invoke(diagnose, [log_path, "--model", "stribeck", "--db", target])
    assert r.exit_code == 2 and "--apply" in r.output
