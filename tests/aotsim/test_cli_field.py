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
        }
    assert "data:image/png;base64," in report.read_text()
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


def test_sweep_json_and_csv(db, tmp_path):
    out = tmp_path / "s.csv"
    res = CliRunner().invoke(
        main,
        [
            "sweep",
            SHORT,
            "--vary",
            "oscillator.force_amplitude=10kN:20kN:2",
            "--db",
            str(db),
            "--combo",
            "G105/OBM/shale",
            "--workers",
            "0",
            "--out",
            str(out),
            "--plots",
            str(tmp_path / "plots"),
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert doc["points"] == 2 and doc["skipped"] == 0
    assert doc["rows"][1]["delta_wob_N"] > doc["rows"][0]["delta_wob_N"]
    assert out.exists() and len(out.read_text().splitlines()) == 3
    assert doc["plots"] and Path(doc["plots"][0]).exists()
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
