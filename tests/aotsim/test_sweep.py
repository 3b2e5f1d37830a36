"""Sweeps on Dask distributed, resumable CSV output, per-combination ΔWOB and its uncertainty."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from aotsim.case import load_case
from aotsim.field.combos import ALL_COMBOS, combo_wob, sample_parameter_sets
from aotsim.errors import CaseError
from aotsim.field.sweep import grid, parse_vary, sweep

SHORT = Path(__file__).with_name("data") / "short.toml"
STRIBECK = {
    "model": "stribeck",
    "target": "coefficient",
    "params": {
        "mu_c": {"value": 0.2},
        "mu_s": {"value": 0.28},
        "v_s": {"value": 1e-3},
        "delta": {"value": 1.0},
    },
}


@pytest.fixture(scope="module")
def case():
    return load_case(SHORT)


def _strip(rows):
    return [{k: v for k, v in r.items() if k != "elapsed_s"} for r in rows]


class TestParseVary:
    def test_range_with_units_in_si(self):
        v = parse_vary("oscillator.force_amplitude=10kN:50kN:5")
        assert v.key == "oscillator.force_amplitude"
        assert v.values == (10e3, 20e3, 30e3, 40e3, 50e3)
        assert parse_vary("oscillator.frequency=8Hz:24Hz:5").values == (8, 12, 16, 20, 24)
        assert parse_vary("oscillator.distance_from_bit=100m:2000m:20").values[-1] == 2000.0

    def test_list_and_grid(self):
        a = parse_vary("oscillator.frequency=8Hz,16Hz")
        b = parse_vary("oscillator.force_amplitude=10kN:30kN:3")
        pts = grid([a, b])
        assert len(pts) == 6 and pts[0] == {
            "oscillator.frequency": 8.0,
            "oscillator.force_amplitude": 10e3,
        }

    @pytest.mark.parametrize(
        "bad", ["nokey", "x=1kN:2m:3", "x=1kN:2kN", "x=1kN:2kN:zero", "x=blorp:2:3"]
    )
    def test_bad_vary(self, bad):
        with pytest.raises(CaseError):
            parse_vary(bad)


@pytest.mark.slow
def test_two_worker_local_cluster_gives_exactly_the_serial_results(case):
    varies = [
        parse_vary("oscillator.force_amplitude=10kN:30kN:3"),
        parse_vary("oscillator.frequency=10Hz,20Hz"),
    ]
    sets = {"G105/OBM/shale": STRIBECK, "G105/WBM/shale": STRIBECK}
    serial = sweep(case, varies, sets, workers=0)
    dist = sweep(case, varies, sets, workers=2)
    assert len(serial.rows) == 12
    assert _strip(serial.rows) == _strip(dist.rows)  # bit for bit
    # the WBM combination runs with the case's [fluids.WBM] table: less damping
    obm = [r for r in serial.rows if r["combo"] == "G105/OBM/shale"]
    wbm = [r for r in serial.rows if r["combo"] == "G105/WBM/shale"]
    assert all(a["delta_wob_N"] != b["delta_wob_N"] for a, b in zip(obm, wbm))


def test_thread_pool_gives_exactly_the_serial_results(case):
    varies = [parse_vary("oscillator.force_amplitude=10kN:30kN:3")]
    sets = {"G105/OBM/shale": STRIBECK, "G105/WBM/shale": STRIBECK}
    serial = sweep(case, varies, sets, workers=0)
    threads = sweep(case, varies, sets, workers=2, scheduler="threads")
    assert len(threads.rows) == 6
    assert _strip(serial.rows) == _strip(threads.rows)  # bit for bit, in any finishing order


def test_results_stream_to_csv_and_resume_skips_finished_points(case, tmp_path):
    out = tmp_path / "sweep.csv"
    varies = [parse_vary("oscillator.force_amplitude=10kN:30kN:3")]
    first = sweep(case, varies, {"run": STRIBECK}, workers=0, out=out)
    with open(out, newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0][:3] == ["index", "combo", "oscillator.force_amplitude"]
    assert len(rows) == 4
    # a crash after the first point: only that row survives
    out.write_text("\n".join(",".join(r) for r in rows[:2]) + "\n")
    again = sweep(case, varies, {"run": STRIBECK}, workers=0, out=out, resume=True)
    assert again.skipped == 1
    assert _strip(again.rows) == _strip(first.rows)
    df = again.to_pandas()  # SI units in the column names, both indices
    assert list(df["delta_wob [N]"]) == [r["delta_wob_N"] for r in again.rows]
    assert list(df["net [N]"]) == [r["delta_wob_net_N"] for r in again.rows]
    assert list(df["oscillator.force_amplitude [N]"]) == [
        r["oscillator.force_amplitude"] for r in again.rows
    ]
    assert "run" in again._repr_html_() and "SweepResult(" in repr(again)
    line = again.plot().lines[0]  # one swept key: ΔWOB [kN] against it, as --plots draws
    assert list(line.get_ydata()) == pytest.approx([r["delta_wob_N"] / 1e3 for r in again.rows])
    with open(out, newline="") as fh:
        assert len(list(csv.reader(fh))) == 4


def test_combo_table_lists_missing_combinations(case):
    table = combo_wob(case, {"G105/OBM/shale": STRIBECK, "S135/WBM/limestone": STRIBECK})
    assert [r.combo for r in table.rows] == ["G105/OBM/shale", "S135/WBM/limestone"]
    assert len(table.missing) == 10 and set(table.missing) < set(ALL_COMBOS)
    d = table.to_dict()
    row = d["rows"][0]
    assert set(row) >= {
        "steel",
        "fluid",
        "rock",
        "model",
        "delta_wob_N",
        "delta_wob_lo_N",
        "delta_wob_hi_N",
        "vibration_length_m",
    }
    assert row["delta_wob_N"] > 0
    assert row["combo"] == "G105/OBM/shale" and row["index"] == "net"
    assert row["indices"]["net_N"] == row["delta_wob_N"]  # the nominal, no samples drawn
    # in a notebook: a table, a frame with units, a screen-sized repr, the report's figure
    html = table._repr_html_()
    assert "G105/OBM/shale" in html and "static→dynamic" in html and "<script" not in html
    df = table.to_pandas()
    assert list(df.index) == ["G105/OBM/shale", "S135/WBM/limestone"]
    assert df.loc["G105/OBM/shale", "delta_wob [N]"] == table.rows[0].delta_wob_N
    assert df.loc["S135/WBM/limestone", "band_high [N]"] == table.rows[1].band["high_N"]
    assert repr(table).startswith("WobTable(") and "2 combinations" in repr(table)
    ax = table.plot()
    heights = sorted(b.get_height() for b in ax.patches)
    assert heights == pytest.approx(sorted(r.delta_wob_N / 1e3 for r in table.rows))


def test_sampling_respects_bounds_and_covariance():
    cov = np.diag([1e-4, 1e-4, 1e-8, 1e-2])
    pset = dict(
        STRIBECK, covariance={"names": ["mu_c", "mu_s", "v_s", "delta"], "matrix": cov.tolist()}
    )
    draws = sample_parameter_sets(pset, 400, seed=1)
    v_s = np.array([d["params"]["v_s"]["value"] for d in draws])
    mu_c = np.array([d["params"]["mu_c"]["value"] for d in draws])
    assert np.all(v_s >= 1e-6)  # truncated to the lower bound of v_s
    assert np.std(mu_c) == pytest.approx(0.01, rel=0.15)
    assert np.mean(mu_c) == pytest.approx(0.2, abs=0.003)
    with pytest.raises(ValueError, match="no covariance"):
        sample_parameter_sets(STRIBECK, 3)


def test_sampling_a_joint_fit_of_replicates_draws_their_deviations_too(case):
    # the models the diagnosis asks for on the bundled WBM logs are joint fits with the
    # replicate term: their covariance holds rep_1 … rep_{G-1}, which the unbound
    # model does not have (aotsim wob --samples failed on them with a KeyError)
    from aotfit import synth
    from aotfit.identify import fit

    # (no parameter at a bound here, so the truncation leaves the spread of mu_c as fitted)
    truth = dict(mu_c=0.2, mu_s=0.28, v_s=1e-3, delta=1.0)
    logs = [
        synth.tribometer("stribeck", truth | {"mu_c": mu}, seed=s, noise=0.01, stage_duration=6.0)
        for s, mu in ((1, 0.19), (2, 0.2), (3, 0.21))
    ]
    pset = fit("stribeck+replicate", logs, seed=0).to_dict()
    assert [n for n in pset["covariance"]["names"] if n.startswith("rep_")] == ["rep_1", "rep_2"]
    draws = sample_parameter_sets(pset, 200, seed=4)
    reps = np.array([[d["params"][f"rep_{g}"]["value"] for g in (1, 2, 3)] for d in draws])
    assert np.allclose(reps.sum(axis=1), 0.0, atol=1e-15)  # rep_3 = -(rep_1 + rep_2)
    assert np.std(reps[:, 0]) > 0  # drawn, not held
    names = pset["covariance"]["names"]
    cov = np.array(pset["covariance"]["matrix"], float)
    i = names.index("mu_c")
    mu_c = np.array([d["params"]["mu_c"]["value"] for d in draws])
    assert np.std(mu_c) == pytest.approx(np.sqrt(cov[i, i]), rel=0.2)
    table = combo_wob(case, {"G105/WBM/shale": pset}, samples=2, seed=0, band=False)
    assert table.rows[0].samples == 2 and table.rows[0].delta_wob_lo_N is not None
    broken = dict(pset, covariance=dict(pset["covariance"], names=[*names[:-1], "zeta"]))
    with pytest.raises(ValueError, match="zeta"):
        sample_parameter_sets(broken, 3)


@pytest.mark.slow
def test_delta_wob_interval_shrinks_as_the_fit_noise_falls(case):
    from aotfit import synth
    from aotfit.identify import fit

    truth = dict(mu_c=0.2, mu_s=0.28, v_s=1e-3, delta=1.0)
    widths = {}
    for noise in (0.04, 0.005):
        log = synth.tribometer("stribeck", truth, seed=3, noise=noise, stage_duration=10.0)
        pset = fit("stribeck", [log], seed=0).to_dict()
        table = combo_wob(case, {"G105/OBM/shale": pset}, samples=12, seed=5, band=False)
        r = table.rows[0]
        widths[noise] = r.delta_wob_hi_N - r.delta_wob_lo_N
        assert r.delta_wob_lo_N <= r.delta_wob_N <= r.delta_wob_hi_N
    assert widths[0.005] < 0.5 * widths[0.04], (
        f"90 % interval of ΔWOB: {widths[0.04]:.1f} N at 4 % noise, "
        f"{widths[0.005]:.1f} N at 0.5 % noise"
    )


def test_plot_axes_in_engineering_units():
    from aotsim.field.figures import axis_label as _label, display

    force = parse_vary("oscillator.force_amplitude=10kN:50kN:5")
    freq = parse_vary("oscillator.frequency=8Hz:24Hz:3")
    assert _label(force) == "force amplitude [kN]" and display(force)[0] == 1e-3
    assert _label(freq) == "frequency [Hz]"
    assert _label(parse_vary("operation.rop=5m/h,15m/h")) == "rop [m/h]"
    assert _label(parse_vary("pump.flow_rate=1500L/min,2000L/min")) == "flow rate [L/min]"
    # an unlisted key by its dimension
    assert _label(parse_vary("operation.wob=20kN,30kN")) == "wob [kN]"
