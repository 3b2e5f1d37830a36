"""The aotfit command line through click's CliRunner: output schemas, exit codes, transactions."""

from __future__ import annotations

import json
import shutil
import socket

import pytest
from click.testing import CliRunner

from aotfit import synth
from aotfit.cli import main
from aotfit.db import Database
from tests.aotfit.dbcases import DATA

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
    with Database(db, create=False) as d:
        return {"logs": len(d.list_logs()), "fits": len(d.list_fits())}


def test_fit_json_schema_and_db_row(logs, target):
    db = target
    res = _run(["fit", *logs["tri"], "--model", "stribeck", "--db", db, "--json"])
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


def test_a_bad_log_leaves_the_database_as_it_was(logs, target):
    db = target
    assert _run(["fit", logs["tri"][0], "--model", "coulomb", "--db", db]).exit_code == 0
    before = _rows(db)
    res = CliRunner().invoke(
        main, ["fit", logs["tri"][1], logs["bad"], "--model", "coulomb", "--db", db]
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


def test_db_list_show_export_import_round_trip(logs, tmp_path, new_target):
    db = new_target()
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
    # --json: one object that carries the export (or says where it went)
    wrapped = json.loads(_run(["db", "export", "--db", str(db), "--json"]).stdout)
    assert wrapped == {"format": "json", "out": None, "sets": 2, "export": doc}
    wrapped = json.loads(
        _run(["db", "export", "--db", str(db), "--format", "csv", "--json"]).stdout
    )
    assert wrapped["sets"] == 2 and wrapped["export"].rstrip() == csv_text.rstrip()
    res = _run(["db", "export", "--db", str(db), "--out", str(tmp_path / "e.json"), "--json"])
    assert json.loads(res.stdout) == {"format": "json", "out": str(tmp_path / "e.json"), "sets": 2}
    assert json.loads((tmp_path / "e.json").read_text()) == doc
    db2 = new_target()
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


def test_db_list_shows_level_kind(logs, target):
    _run(["fit", logs["tri"][0], "--model", "coulomb", "--db", target])
    with Database(target) as d:  # a fit whose levels are forces (no normal force known)
        fit = d.get_fit(1)
        fit["level_kind"] = "force"
        d.add_fit(fit)
    listing = json.loads(_run(["db", "list", "--db", target, "--json"]).stdout)
    assert [f["level_kind"] for f in listing["fits"]] == ["coefficient", "force"]
    header = _run(["db", "list", "--db", target]).stdout.splitlines()[0]
    assert header.split()[-1] == "level_kind"
    assert "friction levels: forces in N" in _run(["db", "show", "2", "--db", target]).stdout
    assert "friction levels" not in _run(["db", "show", "1", "--db", target]).stdout


def test_same_fit_into_sqlite_and_postgresql_exports_the_same_parameters(logs, pg_server, tmp_path):
    """Acceptance: `aotfit fit --db postgresql://...` stores fits; both exports agree."""
    schema, url = pg_server.new_schema()
    try:
        exports = []
        for db in (str(tmp_path / "same.sqlite"), url):
            res = _run(["fit", *logs["tri"], "--model", "stribeck", "--db", db, "--json"])
            assert json.loads(res.stdout)["fit_id"] == 1
            exports.append(json.loads(_run(["db", "export", "--db", db]).stdout))
        sqlite_doc, pg_doc = exports
        for a, b in zip(sqlite_doc["sets"], pg_doc["sets"], strict=True):
            assert a["params"] == b["params"] and a["metrics"] == b["metrics"]
            assert a["covariance"] == b["covariance"] and a["combo"] == b["combo"]
            assert a["provenance"]["logs"] == b["provenance"]["logs"]
    finally:
        pg_server.drop_schema(schema)


def _closed_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize(
    "args",
    [
        ["fit", "{tri0}", "--model", "coulomb"],
        ["db", "list"],
        ["db", "show", "1"],
        ["db", "export"],
        ["db", "import", "{export}"],
        ["db", "migrate"],
    ],
)
@pytest.mark.parametrize("url", ["unreachable", "postgresql://lab:s3cret@host:notaport/db",
                                 "mysql://lab:s3cret@host/db"])  # fmt: skip
def test_bad_database_url_exits_2_with_one_line_and_no_password(logs, args, url):
    if url == "unreachable":
        url = f"postgresql://lab:s3cret@127.0.0.1:{_closed_port()}/fits"
    args = [a.format(tri0=logs["tri"][0], export=DATA / "v1_export.json") for a in args]
    res = CliRunner().invoke(main, [*args, "--db", url])
    assert res.exit_code == 2, res.output
    assert res.stderr.startswith("aotfit: error: ") and res.stderr.count("\n") == 1
    assert "s3cret" not in res.output and "Traceback" not in res.output


def test_refused_login_exits_2_without_the_password(logs, pg_server):
    from aotfit.db.target import parse_target

    password = parse_target(pg_server.admin_url).password
    wrong = pg_server.admin_url.replace(f":{password}@", ":wrong-s3cret@")
    for args in (["fit", logs["tri"][0], "--model", "coulomb"], ["db", "list"]):
        res = CliRunner().invoke(main, [*args, "--db", wrong])
        assert res.exit_code == 2 and "password authentication failed" in res.stderr
        assert res.stderr.count("\n") == 1
        assert "wrong-s3cret" not in res.output and password not in res.output


def test_db_migrate_command(tmp_path):
    db = tmp_path / "v1.sqlite"
    shutil.copyfile(DATA / "v1.sqlite", db)
    res = _run(["db", "migrate", "--db", str(db)])
    assert res.stdout.strip() == f"{db}: migrated from schema version 1 to 2"
    doc = json.loads(_run(["db", "migrate", "--db", str(db), "--json"]).stdout)
    assert doc == {"db": str(db), "from_version": None, "version": 2}
    res = CliRunner().invoke(main, ["db", "migrate", "--db", str(tmp_path / "none.sqlite")])
    assert res.exit_code == 2 and "no such database" in res.stderr


def test_db_option_from_the_environment(logs, tmp_path, monkeypatch):
    db = tmp_path / "env.sqlite"
    monkeypatch.setenv("AOTFIT_DB", str(db))
    assert _run(["fit", logs["tri"][0], "--model", "coulomb"]).exit_code == 0
    assert len(json.loads(_run(["db", "list", "--json"]).stdout)["fits"]) == 1
