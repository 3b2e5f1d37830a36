"""``aotsim wob`` and ``aotsim sweep`` through click's CliRunner."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from aotsim.cli import main

SHORT = str(Path(__file__).with_name("data") / "short.toml")


@pytest.fixture(scope="module")
def db(tmp_path_factory):
    """A database with stribeck fits for two combinations (one with two fits)."""
    from aotfit import synth
    from aotfit.cli import main as aotfit_main

    d = tmp_path_factory.mktemp("db")
    path = d / "p.sqlite"
    truth = dict(mu_c=0.2, mu_s=0.28, v_s=1e-3, delta=1.0)
    for combo, mu in (("G105/OBM/shale", 0.2), ("S135/WBM/sandstone", 0.3)):
        s, f, r = combo.split("/")
        lg = synth.tribometer(
            "stribeck",
            truth | {"mu_c": mu, "mu_s": 1.4 * mu},
            seed=1,
            stage_duration=6.0,
            meta=dict(steel=s, fluid=f, rock=r, replicate=1),
        )
        p = synth.write(lg, d / f"{s}_{f}_{r}.csv")
        for spec in ("coulomb", "stribeck"):
            res = CliRunner().invoke(
                aotfit_main, ["fit", str(p), "--model", spec, "--db", str(path)]
            )
            assert res.exit_code == 0, res.output
    return path


def test_wob_json_rows_missing_and_model_choice(db, tmp_path):
    report = tmp_path / "wob.html"
    res = CliRunner().invoke(
        main, ["wob", SHORT, "--db", str(db), "--json", "--report", str(report)]
    )
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert doc["case"] == "short"
    assert {(r["steel"], r["fluid"], r["rock"]) for r in doc["rows"]} == {
        ("G105", "OBM", "shale"),
        ("S135", "WBM", "sandstone"),
    }
    assert all(r["model"] == "stribeck" for r in doc["rows"])  # the latest fit
    assert len(doc["missing"]) == 10
    for r in doc["rows"]:
        assert set(r) >= {
            "steel",
            "fluid",
            "rock",
            "model",
            "delta_wob_N",
            "delta_wob_lo_N",
            "delta_wob_hi_N",
            "vibration_length_m",
            "band",
            "flags",
            "unidentified",
            "extrapolated",
        }
        # every row carries the model-form band with named cases, spanning the answer
        band = r["band"]
        assert band["low_N"] <= r["delta_wob_N"] <= band["high_N"], band
        names = [c["name"] for c in band["cases"]]
        assert "excitation study" in names and "tool 200 m from the bit" in names, names
        assert all(c["delta_wob_N"] is not None for c in band["cases"]), band
    html = report.read_text()
    assert "data:image/png;base64," in html and "model-form band" in html
    res = CliRunner().invoke(
        main, ["wob", SHORT, "--db", str(db), "--model", "coulomb", "--combo", "G105/OBM/shale"]
    )
    assert res.exit_code == 0, res.output
    assert "coulomb" in res.stdout and "G105/OBM/shale" in res.stdout


def test_wob_bad_input_exit_2(db):
    res = CliRunner().invoke(main, ["wob", SHORT, "--db", str(db), "--combo", "G105-OBM"])
    assert res.exit_code == 2 and "Traceback" not in res.output
    res = CliRunner().invoke(main, ["wob", SHORT, "--db", "/nonexistent.sqlite"])
    assert res.exit_code == 2 and "no such database" in res.stderr


def _without_times(doc):
    """A command's JSON with its wall-clock fields left out (they differ between runs)."""
    if isinstance(doc, dict):
        return {k: _without_times(v) for k, v in doc.items() if "elapsed" not in k}
    if isinstance(doc, list):
        return [_without_times(v) for v in doc]
    return doc


def test_wob_on_threads_gives_exactly_the_serial_table(db, monkeypatch):
    import concurrent.futures

    pools = []

    class Spy(concurrent.futures.ThreadPoolExecutor):
        def __init__(self, max_workers=None, **kw):
            pools.append(max_workers)
            super().__init__(max_workers=max_workers, **kw)

    monkeypatch.setattr(concurrent.futures, "ThreadPoolExecutor", Spy)
    serial = CliRunner().invoke(main, ["wob", SHORT, "--db", str(db), "--json"])
    assert pools == []  # the default: serially, here
    threads = CliRunner().invoke(main, ["wob", SHORT, "--db", str(db), "--threads", "2", "--json"])
    assert serial.exit_code == 0 and threads.exit_code == 0, threads.output
    assert pools == [2, 2]  # the nominal runs, then the bands' cases, on two threads
    a, b = json.loads(serial.stdout), json.loads(threads.stdout)
    assert len(a["rows"]) == 2 and all(r["band"]["cases"] for r in a["rows"])
    assert _without_times(a) == _without_times(b)  # rows and bands bit for bit


@pytest.mark.parametrize(
    "extra, says",
    [
        (["--threads", "2", "--workers", "2"], "leave out --workers"),
        (["--threads", "2", "--scheduler", "tcp://127.0.0.1:1"], "leave out --scheduler"),
        (["--threads", "0"], "--threads"),
    ],
)
@pytest.mark.parametrize("command", ["wob", "sweep"])
def test_threads_with_another_place_to_run_exits_2(db, tmp_path, command, extra, says):
    args = [command, SHORT, "--db", str(db), *extra]
    if command == "sweep":
        args += ["--vary", "oscillator.frequency=10Hz", "--out", str(tmp_path / "s.csv")]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 2 and says in res.stderr, res.output
    assert "Traceback" not in res.output and not (tmp_path / "s.csv").exists()


def test_sweep_json_and_csv(db, tmp_path):
    out = tmp_path / "s.csv"
    two_points = [
        "sweep",
        SHORT,
        "--vary",
        "oscillator.force_amplitude=10kN:20kN:2",
        "--db",
        str(db),
        "--combo",
        "G105/OBM/shale",
        "--json",
    ]
    res = CliRunner().invoke(
        main,
        [*two_points, "--workers", "0", "--out", str(out), "--plots", str(tmp_path / "plots")],
    )
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert doc["points"] == 2 and doc["skipped"] == 0
    assert doc["rows"][1]["delta_wob_N"] > doc["rows"][0]["delta_wob_N"]
    assert out.exists() and len(out.read_text().splitlines()) == 3
    assert doc["plots"] and Path(doc["plots"][0]).exists()
    res = CliRunner().invoke(
        main, [*two_points, "--threads", "2", "--out", str(tmp_path / "t.csv")]
    )
    assert res.exit_code == 0, res.output
    on_threads = json.loads(res.stdout)["rows"]
    key = lambda r: r["oscillator.force_amplitude"]  # noqa: E731  (any finishing order)
    assert _without_times(sorted(on_threads, key=key)) == _without_times(
        sorted(doc["rows"], key=key)
    )
    res = CliRunner().invoke(
        main,
        [
            "sweep",
            SHORT,
            "--vary",
            "oscillator.frequncy=1Hz:2Hz:2",
            "--workers",
            "0",
            "--out",
            str(tmp_path / "x.csv"),
        ],
    )
    assert res.exit_code == 2 and "frequncy" in res.stderr


@pytest.fixture(scope="module")
def pg_db(db, pg_server):
    """The same fits as ``db``, in a PostgreSQL database (imported from its export)."""
    from aotfit.db import Database

    schema, url = pg_server.new_schema()
    with Database(db, create=False) as src, Database(url) as dst:
        dst.import_export(src.export(all_fits=True))
    yield url
    pg_server.drop_schema(schema)


def test_wob_and_sweep_from_postgresql_match_sqlite(db, pg_db, tmp_path):
    """aotsim wob|sweep --db postgresql://...: the same answers as from the SQLite file."""
    docs = []
    for source in (str(db), pg_db):
        wob = CliRunner().invoke(main, ["wob", SHORT, "--db", source, "--json"])
        assert wob.exit_code == 0, wob.output
        sweep = CliRunner().invoke(
            main,
            ["sweep", SHORT, "--vary", "oscillator.force_amplitude=10kN:20kN:2", "--db", source,
             "--combo", "G105/OBM/shale", "--workers", "0", "--out", str(tmp_path / "s.csv"),
             "--json"],
        )  # fmt: skip
        assert sweep.exit_code == 0, sweep.output
        run = CliRunner().invoke(
            main, ["run", SHORT, "--db", source, "--combo", "G105/OBM/shale", "--json"]
        )
        assert run.exit_code == 0, run.output
        docs.append((json.loads(wob.stdout), json.loads(sweep.stdout), json.loads(run.stdout)))
    (w1, s1, r1), (w2, s2, r2) = docs
    key = ("combo", "steel", "fluid", "rock", "model", "delta_wob_N", "indices")
    key += ("vibration_length_m",)
    for rows in (w1["rows"], w2["rows"], s1["rows"], s2["rows"]):
        assert rows, "no rows to compare"
    for r in w1["rows"] + w2["rows"]:  # a key absent from a row would compare None with None
        missing = [k for k in key if k not in r]
        assert not missing, f"wob row without {missing}"
    assert [{k: r[k] for k in key} for r in w1["rows"]] == [
        {k: r[k] for k in key} for r in w2["rows"]
    ]
    assert [r["combo"] for r in w1["rows"]] == ["G105/OBM/shale", "S135/WBM/sandstone"]
    for r in s1["rows"] + s2["rows"]:
        assert "combo" in r and "indices" in r, r
    assert [r["delta_wob_N"] for r in s1["rows"]] == [r["delta_wob_N"] for r in s2["rows"]]
    assert r1["delta_wob_N"] == r2["delta_wob_N"]
    from aotfit.db.target import parse_target

    password = parse_target(pg_db).password
    assert all(password not in json.dumps(doc) for doc in (w2, s2, r2))


@pytest.mark.parametrize("command", [["wob", SHORT], ["run", SHORT, "--combo", "G105/OBM/shale"]])
def test_bad_database_url_exits_2_without_the_password(command):
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    for url in (f"postgresql://lab:s3cret@127.0.0.1:{port}/x", "postgresql://lab:s3cret@h:x/db"):
        res = CliRunner().invoke(main, [*command, "--db", url])
        assert res.exit_code == 2, res.output
        assert res.stderr.count("\n") == 1 and "s3cret" not in res.output
        assert "Traceback" not in res.output
