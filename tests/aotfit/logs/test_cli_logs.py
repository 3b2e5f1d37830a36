"""The log options on the command line: --profile, --column, --force-sign, --normal-load."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from aotfit import synth
from aotfit.cli import main
from tests.aotfit.logs.conftest import PROFILES

UMT = str(PROFILES / "example_umt.csv")
UMT_PROFILE = str(PROFILES / "example_umt.toml")
FAST = ["--method", "lsq", "--no-db", "--json"]


def _json(args: list[str]) -> dict:
    res = CliRunner().invoke(main, args, catch_exceptions=False)
    assert res.exit_code == 0, res.output
    assert "RuntimeWarning" not in res.stderr, res.stderr
    return json.loads(res.stdout)


def _error(args: list[str]) -> str:
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output
    assert len(res.stderr.strip().splitlines()) == 1, res.stderr
    return res.stderr


@pytest.mark.parametrize("command", ["fit", "compare", "diagnose", "explain"])
def test_every_log_command_has_the_log_options(command: str) -> None:
    res = CliRunner().invoke(main, [command, "--help"])
    for option in ("--profile", "--column", "--force-sign", "--normal-load", "--unsigned-force"):
        assert option in res.output, (command, option)


def test_vendor_csv_fits_through_the_profile() -> None:
    doc = _json(["fit", UMT, "--profile", UMT_PROFILE, "--model", "coulomb", *FAST])
    assert doc["params"]["mu_c"]["value"] == pytest.approx(0.12, rel=0.1)
    prov = doc["logs"][0]["provenance"]
    assert prov["profile"]["path"] == UMT_PROFILE
    assert prov["columns"]["friction_force"] == "Fx (N)"
    assert prov["sign"]["flipped"] is True


def test_vendor_csv_without_profile_is_one_line_naming_columns() -> None:
    msg = _error(["fit", UMT, "--model", "coulomb", "--no-db"])
    assert "could not place columns 'Fx (N)', 'Fz (N)'" in msg
    assert "--profile FILE" in msg and "--column CANONICAL=HEADER" in msg


def test_column_options_place_the_vendor_columns() -> None:
    doc = _json(
        [
            "fit",
            UMT,
            "--column",
            "friction_force=Fx (N)",
            "--column",
            "normal_force=Fz (N)",
            "--column",
            "position=Displ(microns)",
            "--model",
            "coulomb",
            *FAST,
        ]
    )
    assert doc["params"]["mu_c"]["value"] == pytest.approx(0.12, rel=0.1)
    assert doc["logs"][0]["provenance"]["profile"] is None


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--profile", "nope.toml"], "cannot read the profile"),
        (["--column", "frict=Fx"], "expected a canonical column name"),
        (["--normal-load", "5"], "expected a number with its unit"),
        (["--force-sign", "flip", "--unsigned-force"], "cannot be combined"),
    ],
)
def test_bad_log_options_are_one_line(args: list[str], needle: str) -> None:
    assert needle in _error(["fit", UMT, "--model", "coulomb", "--no-db", *args])


def test_bad_log_options_on_diagnose_are_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('sign = "sometimes"\n')
    msg = _error(["diagnose", UMT, "--model", "coulomb", "--profile", str(bad)])
    assert msg.startswith(f"aotfit: error: {bad}: key 'sign'")


def test_real_file_sign_auto_as_is_and_profile(real_file: Path) -> None:
    auto = _json(["fit", str(real_file), "--model", "coulomb", *FAST])
    sign = auto["logs"][0]["provenance"]["sign"]
    assert sign["flipped"] is True and sign["positive_work_share"] == pytest.approx(0.824, abs=5e-3)
    assert any("flipped" in w for w in auto["warnings"])
    assert auto["logs"][0]["warnings"][0].startswith("friction sign flipped")
    as_is = _json(["fit", str(real_file), "--model", "coulomb", "--force-sign", "as-is", *FAST])
    assert as_is["logs"][0]["provenance"]["sign"]["flipped"] is False
    profile = str(PROFILES / "frictionmodels.toml")
    by_profile = _json(["fit", str(real_file), "--model", "coulomb", "--profile", profile, *FAST])
    assert by_profile["logs"][0]["provenance"]["sign"]["flipped"] is True
    assert by_profile["params"]["mu_c"]["value"] == pytest.approx(
        auto["params"]["mu_c"]["value"], rel=1e-6
    )


def test_force_and_displacement_only_fits_force_levels(tmp_path: Path) -> None:
    log = synth.shaker("coulomb", {"mu_c": 0.25}, duration=1.0, normal_column=False, seed=4)
    path = str(synth.write(log, tmp_path / "damper.csv"))
    doc = _json(["fit", path, "--model", "coulomb", *FAST])
    assert doc["target"] == "force_level"
    assert doc["params"]["mu_c"]["value"] == pytest.approx(0.25 * 40.0, rel=0.02)  # N
    assert doc["logs"][0]["provenance"]["normal_force"] == {"source": "none", "value_N": None}
    with_load = _json(["fit", path, "--model", "coulomb", "--normal-load", "40 N", *FAST])
    assert with_load["target"] == "force"
    assert with_load["params"]["mu_c"]["value"] == pytest.approx(0.25, rel=0.02)
    assert with_load["logs"][0]["provenance"]["normal_force"]["source"] == "option"
