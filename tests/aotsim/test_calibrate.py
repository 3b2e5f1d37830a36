"""Hook loads as a field engineer uses them: trip sheets, calibration, string-scale diagnosis."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from aotsim.hookload.calibrate import TripPoints, calibrate, diagnose_trips
from aotsim.case import load_case
from aotsim.errors import CaseError
from aotsim.hookload.static import canonical_mode, compare_measured, read_measured, static_profile
from aotsim.hookload.trip import elements, hook_load

ROOT = Path(__file__).resolve().parents[2]
JHW = ROOT / "datasets" / "wells" / "jhw-x.toml"
MU = 0.25


@pytest.fixture(scope="module")
def case():
    """JHW-X read for a hook load only, on a 2 m grid (the calibration's cost)."""
    return load_case(JHW, {"numerics.ds": "2 m"}, purpose="hookload")


def _trips(case, mu=MU, noise=0.003, seed=3, **hidden) -> dict:
    """Synthetic pick-up and slack-off trips, 1500 m to TD, with a hidden effect."""
    rng = np.random.default_rng(seed)
    rows = {"depth": [], "measured": [], "mode": [], "speed": None}
    for d in np.arange(1500.0, 5521.0, 200.0):
        el = elements(case, float(d))
        for mode, sign in (("trip_out", 1.0), ("trip_in", -1.0)):
            h = hook_load(el, sign, mu, **hidden) * (1.0 + noise * rng.standard_normal())
            rows["depth"].append(float(d))
            rows["measured"].append(h)
            rows["mode"].append(mode)
    rows["depth"], rows["measured"] = np.array(rows["depth"]), np.array(rows["measured"])
    return rows


def test_fast_trip_integration_is_the_static_profile(case):
    for mode, sign in (("trip_out", 1.0), ("trip_in", -1.0), ("rotating", 0.0)):
        for contact in ("soft_string", "johancsik", "study"):
            ref = static_profile(case, mode, 0.3, 4300.0, contact=contact).hookload
            got = hook_load(elements(case, 4300.0), sign, 0.3, contact=contact)
            assert got == pytest.approx(ref, rel=1e-12), (mode, contact)
    # rotating: no axial friction
    assert static_profile(case, "rotating", 0.5).hookload == pytest.approx(
        static_profile(case, "rotating", 0.0).hookload
    )


def test_calibration_recovers_a_known_friction_factor(case):
    pts = TripPoints(case, _trips(case))
    cal = calibrate(pts)
    for direction in ("pick-up", "slack-off"):
        assert abs(cal[direction]["mu"] - MU) < 0.01, cal
        assert cal[direction]["mean_error_pct"] < 0.5 and abs(cal[direction]["bias_pct"]) < 0.2
    dg = diagnose_trips(pts, cal)
    assert not dg["directions_disagree"] and "agree" in dg["verdict"], dg["verdict"]


def test_hidden_weight_error_is_named_and_one_mu_reconciles_both_directions(case):
    """The string is 10 % heavier than the case says: the weight factor, not two μ."""
    pts = TripPoints(case, _trips(case, weight=1.10))
    cal = calibrate(pts)
    assert cal["pick-up"]["mu"] - cal["slack-off"]["mu"] > 0.1, cal  # the symptom
    dg = diagnose_trips(pts, cal)
    best = dg["findings"][0]
    assert dg["directions_disagree"] and best["effect"] == "weight factor", dg["verdict"]
    assert best["value"] == pytest.approx(1.10, abs=0.01) and abs(best["mu"] - MU) < 0.01
    assert (
        best["delta_bic"] < -10 and best["held_out_error_pct"] < dg["one_mu"]["held_out_error_pct"]
    )
    assert best["mean_error_pct"] < 0.5, best
    assert dg["verdict"].startswith("weight factor reconciles both directions"), dg["verdict"]
    assert {f["effect"] for f in dg["findings"]} == {
        "weight factor",
        "hook-load offset",
        "surge/swab drag",
        "tool-joint contact",
    }


def test_hidden_block_weight_is_named_as_an_offset(case):
    pts = TripPoints(case, _trips(case, offset=150e3))
    dg = diagnose_trips(pts)
    assert dg["findings"][0]["effect"] == "hook-load offset", dg["verdict"]
    assert dg["findings"][0]["value"] == pytest.approx(150e3, rel=0.05)


def test_trip_sheet_modes_field_words_and_no_silent_default(case, tmp_path):
    assert canonical_mode("Pick-Up") == "trip_out" and canonical_mode("slack off") == "trip_in"
    assert canonical_mode("ROTATING") == "rotating" and canonical_mode("trip_in") == "trip_in"
    assert canonical_mode("reaming") is None
    sheet = tmp_path / "t.csv"
    sheet.write_text("depth [m],hookload [kN]\n3000,700\n4000,800\n")
    with pytest.raises(CaseError, match="no mode column.*--mode"):
        read_measured(case, sheet)
    got = compare_measured(case, sheet, default_mode="pick-up", block_weight=20e3)
    ref = static_profile(case, "trip_out", None, 3000.0).hookload + 20e3
    assert got["model"][0] == pytest.approx(ref) and got["mode"] == ["trip_out"] * 2
    err = 100 * (got["model"] - got["measured"]) / got["measured"]
    assert got["error_pct"] == pytest.approx(err)  # signed
    assert got["bias_pct"] == pytest.approx(np.mean(err))
    assert got["by_mode"]["pick-up"]["n"] == 2
    sheet.write_text("depth,hookload,mode\n3000,700,slack-off\n4000,800,\n")
    with pytest.raises(CaseError, match="blank mode") as info:
        read_measured(case, sheet)
    assert info.value.line == 3


def test_hookload_cli_needs_only_well_string_and_mud(case, tmp_path):
    text = JHW.read_text()
    lean = text[: text.index("[fluid]")] + '[fluid]\ndensity = "1.35 g/cm^3"\n'
    (tmp_path / "lean.toml").write_text(lean)
    rows = _trips(case)
    sheet = tmp_path / "trip.csv"
    lines = ["depth [m],hookload [kN],mode"]
    for d, h, m in zip(rows["depth"], rows["measured"], rows["mode"]):
        lines.append(f"{d},{h / 1e3},{'pick-up' if m == 'trip_out' else 'slack-off'}")
    sheet.write_text("\n".join(lines) + "\n")
    r = subprocess.run(
        [
            sys.executable, "-m", "aotsim.cli", "hookload", str(tmp_path / "lean.toml"),
            "--measured", str(sheet), "--calibrate", "--points", "5",
            "--set", "numerics.ds=2m", "--json",
        ],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["depth_m"][0] == 1500.0 and out["depth_m"][-1] == 5500.0  # the measured range
    assert set(out) >= {"trip_in_N", "trip_out_N", "rotating_N", "drilling_N"}
    cal = out["calibration"]
    assert set(cal) == {"pick-up", "slack-off"}
    for c in cal.values():
        assert set(c) >= {"mu", "mean_error_pct", "max_error_pct", "bias_pct"}
        assert abs(c["mu"] - MU) < 0.01
    assert set(out["diagnosis"]) >= {"findings", "verdict"}
    f = out["diagnosis"]["findings"][0]
    assert set(f) >= {"effect", "mu", "mean_error_pct", "delta_bic", "evidence"}
    assert len(out["measured"]["error_pct"]) == len(rows["depth"])
