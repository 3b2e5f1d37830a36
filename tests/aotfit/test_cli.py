"""The aotfit command line through click's CliRunner: output schemas, exit codes, transactions."""

from __future__ import annotations

import json
import sqlite3

import pytest
from click.testing import CliRunner

from aotfit import synth
from aotfit.cli import main

TRUTH = dict(mu_c=0.2, mu_s=0.3, v_s=1e-3, delta=1.0)


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("logs")
    paths = []
    for rep in (1, 2):
        lg = synth.tribometer(
            "stribeck",
            TRUTH,
            seed=rep,
            stage_duration=8.0,
            meta=dict(steel="G105", fluid="OBM", rock="shale", replicate=rep),
        )
        paths.append(str(synth.write(lg, d / f"r{rep}.csv")))
    sh = synth.shaker(
        "dahl",
        dict(mu_c=0.2, sigma0=1e5, alpha=1.0),
        seed=3,
        duration=1.0,
        meta=dict(steel="S135", fluid="WBM", rock="limestone", replicate=1),
    )
    paths.append(str(synth.write(sh, d / "shaker.csv")))
    bad = d / "bad.csv"
    bad.write_text(
        "# kind: tribometer\n# normal_load [N]: 40\n"
        "time [s],velocity [mm/s],friction_force [N]\n0,1,2\n1,1,x\n2,-1,-2\n"
    )
    return {"tri": paths[:2], "shaker": paths[2], "bad": str(bad)}


def _run(args, **kw):
    return CliRunner().invoke(main, args, catch_exceptions=False, **kw)


def _rows(db):
    con = sqlite3.connect(db)
    try:
        return {t: con.execute(f"SELECT COUNT(*) FROM {t}").fetchone()[0] for t in ("logs", "fits")}
    finally:
        con.close()


def test_fit_json_schema_and_db_row(logs, tmp_path):
    db = tmp_path / "p.sqlite"
    res = _run(["fit", *logs["tri"], "--model", "stribeck", "--db", str(db), "--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)  # exactly one JSON object, nothing else
    assert set(doc) >= {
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
    assert doc["model"] == "stribeck" and doc["method"] == "pso+lsq" and doc["seed"] == 0
    assert set(doc["metrics"]) == {"rmse", "nrmse", "r2", "aic", "bic", "n"}
    for name, p in doc["params"].items():
        assert set(p) >= {"value", "stderr", "unit"}
        assert p["value"] == pytest.approx(TRUTH[name], rel=0.05)
    assert [lg["kind"] for lg in doc["logs"]] == ["tribometer", "tribometer"]
    assert all(len(lg["sha256"]) == 64 for lg in doc["logs"])
    assert _rows(db) == {"logs": 2, "fits": 1}


def test_fit_text_report(logs, tmp_path):
    res = _run(["fit", logs["shaker"], "--model", "dahl", "--no-db"])
    assert res.exit_code == 0, res.output
    assert "sigma0" in res.stdout and "N/m" in res.stdout and "rmse" in res.stdout


@pytest.mark.parametrize(
    "args,needle",
    [
        (["fit", "{bad}", "--model", "stribeck"], "bad.csv:5"),
        (["fit", "{tri0}", "--model", "stribeck+frobnicate"], "unknown term"),
        (["fit", "{tri0}", "--model", "coulomb+stribeck"], "one level"),
        (["fit", "/nonexistent/x.csv", "--model", "coulomb"], "x.csv"),
    ],
)
def test_bad_input_exits_2_with_one_line(logs, tmp_path, args, needle):
    args = [a.format(bad=logs["bad"], tri0=logs["tri"][0]) for a in args]
    res = CliRunner().invoke(main, args + ["--db", str(tmp_path / "x.sqlite")])
    assert res.exit_code == 2, res.output
    assert res.exception is None or isinstance(res.exception, SystemExit)
    assert needle in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1, res.stderr
    assert "Traceback" not in res.output


def test_a_bad_log_leaves_the_database_as_it_was(logs, tmp_path):
    db = tmp_path / "t.sqlite"
    assert _run(["fit", logs["tri"][0], "--model", "coulomb", "--db", str(db)]).exit_code == 0
    before = _rows(db)
    res = CliRunner().invoke(
        main, ["fit", logs["tri"][1], logs["bad"], "--model", "coulomb", "--db", str(db)]
    )
    assert res.exit_code == 2
    assert _rows(db) == before


def test_models_lists_every_term(tmp_path):
    res = _run(["models", "--json"])
    doc = json.loads(res.stdout)
    names = [t["name"] for t in doc["terms"]]
    for n in (
        "coulomb",
        "stribeck",
        "asymmetry",
        "drift",
        "load_exponent",
        "rate_state",
        "dahl",
        "lugre",
        "viscous",
        "offset",
    ):
        assert n in names
    stribeck = next(t for t in doc["terms"] if t["name"] == "stribeck")
    vs = next(p for p in stribeck["params"] if p["name"] == "v_s")
    assert vs["unit"] == "m/s" and vs["lower"] < vs["default"] < vs["upper"]
    text = _run(["models"]).stdout
    assert "load_exponent" in text and "[N/m]" in text


def test_models_with_user_terms(tmp_path):
    f = tmp_path / "mine.py"
    f.write_text(
        "from aotfit.models import Term, ParamSpec\n"
        "T = Term(name='cubic_drag', role='additive', params=(ParamSpec('c3', 'N·s³/m³', 0.0, 0.0,"
        " 1e9, force_scaled=True, doc='cubic drag'),), reference=lambda ctx, p: p['c3']*ctx.v**3,"
        " summary='F -> F + c3·v³', doc='cubic')\n"
    )
    res = _run(["models", "--terms", str(f), "--json"])
    assert "cubic_drag" in [t["name"] for t in json.loads(res.stdout)["terms"]]


def test_db_list_show_export_import_round_trip(logs, tmp_path):
    db = tmp_path / "a.sqlite"
    _run(["fit", *logs["tri"], "--model", "stribeck", "--db", str(db)])
    _run(["fit", logs["shaker"], "--model", "dahl", "--db", str(db)])
    listing = json.loads(_run(["db", "list", "--db", str(db), "--json"]).stdout)
    assert [f["model"] for f in listing["fits"]] == ["stribeck", "coulomb+dahl"]
    shown = json.loads(_run(["db", "show", "1", "--db", str(db), "--json"]).stdout)
    assert shown["model"] == "stribeck" and "mu_s" in shown["params"]
    assert "mu_s" in _run(["db", "show", "1", "--db", str(db)]).stdout
    export = tmp_path / "sets.json"
    _run(["db", "export", "--db", str(db), "--out", str(export)])
    doc = json.loads(export.read_text())
    assert {s["combo"] for s in doc["sets"]} == {"G105/OBM/shale", "S135/WBM/limestone"}
    only = json.loads(_run(["db", "export", "--db", str(db), "--combo", "G105/OBM/shale"]).stdout)
    assert [s["combo"] for s in only["sets"]] == ["G105/OBM/shale"]
    csv_text = _run(["db", "export", "--db", str(db), "--format", "csv"]).stdout
    assert csv_text.splitlines()[0].startswith("id,") and "mu_c" in csv_text.splitlines()[0]
    db2 = tmp_path / "b.sqlite"
    imp = json.loads(_run(["db", "import", str(export), "--db", str(db2), "--json"]).stdout)
    assert len(imp["imported"]) == 2
    again = _run(["db", "export", "--db", str(db2)]).stdout
    assert json.loads(again) == doc


def test_db_show_missing_id_and_missing_db(tmp_path, logs):
    db = tmp_path / "c.sqlite"
    _run(["fit", logs["tri"][0], "--model", "coulomb", "--db", str(db)])
    res = CliRunner().invoke(main, ["db", "show", "99", "--db", str(db)])
    assert res.exit_code == 2 and "99" in res.stderr
    res = CliRunner().invoke(main, ["db", "list", "--db", str(tmp_path / "none.sqlite")])
    assert res.exit_code == 2 and "no such database" in res.stderr
