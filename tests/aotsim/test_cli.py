"""``aotsim`` CLI: JSON contracts, one-line errors with exit code 2."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
JHW = ROOT / "datasets" / "wells" / "jhw-x.toml"
RUN_KEYS = {
    "delta_wob_N",
    "vibration_length_m",
    "hookload_pre_N",
    "hookload_avg_N",
    "wob_N",
    "friction_pre_N",
    "friction_avg_N",
    "nodes",
    "steps",
    "dt_s",
    "ds_m",
    "simulated_s",
    "elapsed_s",
    "node_updates_per_s",
    "friction_model",
    "params_source",
}


def _cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "aotsim.cli", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )


@pytest.fixture(scope="module")
def small_case(tmp_path_factory):
    """JHW-X with a coarse grid and a short run (the CLI path, not the physics, is tested)."""
    text = JHW.read_text()
    text = text.replace('ds = "0.6 m"', 'ds = "6 m"').replace(
        'settle_time = "5 s"', 'settle_time = "1 s"'
    )
    text = text.replace("averaging_cycles = 10", "averaging_cycles = 4")
    p = tmp_path_factory.mktemp("case") / "small.toml"
    p.write_text(text)
    return p


def test_run_json_is_one_object(small_case, tmp_path):
    r = _cli("run", small_case, "--json", "--plots", tmp_path / "plots")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)  # exactly one JSON document
    assert RUN_KEYS <= set(out), RUN_KEYS - set(out)
    assert out["friction_model"] == "coulomb" and out["params_source"] == "case [friction]"
    assert out["delta_wob_N"] > 0 and out["ds_m"] == pytest.approx(6.0, rel=0.01)
    assert r.stderr == "", r.stderr  # silent: no progress bar under --json
    assert sorted(p.name for p in (tmp_path / "plots").iterdir()) == [
        "histories.png",
        "profiles.png",
        "velocity_envelope.png",
    ]


def test_run_with_parameter_set_file(small_case, tmp_path):
    sets = {
        "format": "aotkit-parameter-sets",
        "version": 1,
        "sets": [
            {
                "combo": "G105/OBM/shale",
                "steel": "G105",
                "fluid": "OBM",
                "rock": "shale",
                "model": "stribeck+dahl",
                "params": {
                    "mu_c": {"value": 0.2, "stderr": 0.01, "unit": "-"},
                    "mu_s": {"value": 0.28, "stderr": 0.01, "unit": "-"},
                    "v_s": {"value": 2e-3, "stderr": 1e-4, "unit": "m/s"},
                    "delta": {"value": 1.0, "stderr": 0.1, "unit": "-"},
                    "sigma0": {"value": 1e6, "stderr": 1e4, "unit": "N/m"},
                    "alpha": {"value": 1.0, "stderr": 0.1, "unit": "-"},
                },
                "constants": {"n_ref": 500.0},
                "provenance": {},
            }
        ],
    }
    f = tmp_path / "sets.json"
    f.write_text(json.dumps(sets))
    r = _cli("run", small_case, "--params", f, "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["friction_model"] == "stribeck+dahl"
    assert out["params_source"] == "sets.json:G105/OBM/shale"
    r2 = _cli("run", small_case, "--params", f, "--combo", "X/Y/Z", "--json")
    assert r2.returncode == 2 and r2.stdout == ""
    assert len(r2.stderr.strip().splitlines()) == 1 and "X/Y/Z" in r2.stderr


@pytest.mark.parametrize(
    "args,needle",
    [
        (("run", "missing.toml"), "missing.toml"),
        (("run", "{case}", "--combo", "a/b/c"), "--combo"),
        (("run", "{case}", "--bogus"), "bogus"),
        (("run", "{unstable}", "--json"), "highest mode of the chain"),
        (("hookload", "{badkey}"), "ds_typo"),
    ],
)
def test_bad_input_one_line_exit_2(small_case, tmp_path, args, needle):
    unstable = tmp_path / "unstable.toml"
    unstable.write_text(JHW.read_text().replace('dt = "1.25e-4 s"', 'dt = "1.3e-4 s"'))
    badkey = tmp_path / "badkey.toml"
    badkey.write_text(JHW.read_text().replace("[numerics]\n", "[numerics]\nds_typo = 1\n"))
    args = [a.format(case=small_case, unstable=unstable, badkey=badkey) for a in args]
    r = _cli(*args)
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in r.stderr, r.stderr
    assert r.stdout == ""


def test_hookload_json(small_case, tmp_path):
    csv = tmp_path / "field.csv"
    csv.write_text("depth [m],hookload [kN]\n3000,900\n4000,760\n5000,640\n")
    r = _cli("hookload", small_case, "--measured", csv, "--json", "--points", "4")
    assert r.returncode == 2 and "mode" in r.stderr  # no silent default
    r = _cli(
        "hookload", small_case, "--measured", csv, "--mode", "drilling", "--json", "--points", "4"
    )
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert len(out["depth_m"]) == 4 and len(out["drilling_N"]) == 4
    # the values, against the library's hook load at the same depths (an independent path:
    # one static profile per depth, where the command integrates once along the well)
    from aotsim.case import load_case
    from aotsim.hookload.static import static_profile

    case = load_case(small_case, purpose="hookload")
    for d, got in zip(out["depth_m"], out["drilling_N"]):
        want = static_profile(case, "drilling", None, d).hookload
        assert got == pytest.approx(want, rel=1e-6), (d, got, want)
    model = {d: static_profile(case, "drilling", None, d).hookload for d in (3000, 4000, 5000)}
    errors = [100 * (model[d] - m * 1e3) / (m * 1e3) for d, m in ((3000, 900), (4000, 760),
                                                                   (5000, 640))]  # fmt: skip
    assert out["measured"]["n"] == 3
    assert out["measured"]["max_abs_error_pct"] == pytest.approx(max(map(abs, errors)), rel=1e-9)
    assert out["measured"]["max_abs_error_pct"] > 1.0  # these made-up loads are not the model
