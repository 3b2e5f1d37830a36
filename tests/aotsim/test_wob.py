"""ΔWOB index, vibration length, force-controlled mode and SimResult (issue 4, test 7)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from aotsim import solver
from aotsim.case.friction import WallFriction
from aotsim.solver.wob import (
    INDICES,
    build_result,
    delta_wob,
    static_to_dynamic,
    vibration_length,
)

EA, RHOA, V_ROP = 4.0e8, 30.0, 0.02


def _tool_run(f0, mode="displacement"):
    ch = solver.straight_chain(
        600.0,
        2.0,
        inclination=math.pi / 2,
        q=300.0,
        ea=EA,
        linear_mass=RHOA,
        tool_distance=100.0,
        tool_stiffness=5e8,
    )
    wf = WallFriction(model="coulomb", mu_c=0.25, mu_s=0.25)
    # the study's reading (+F_e on the upper face of a stiff tool): what test 7 verifies
    dr = solver.Drive(
        v_rop=V_ROP, wob=20e3, force_amplitude=f0, frequency=16.0, mode=mode, excitation="study"
    )
    pb = solver.make_problem(ch, wf, dr, settle_time=1.0, averaging_cycles=16, contact="study")
    st, el = solver.simulate(pb)
    r = build_result(pb, st, el)
    j = ch.tool
    return r, 0.5 * (r.v_max[j] - r.v_min[j])


def test_delta_wob_and_vibration_length_rules():
    pre = np.array([0.0, 10.0, 10.0, 10.0])
    avg = np.array([0.0, 10.0, 9.95, 5.0])
    assert delta_wob(pre, avg) == pytest.approx(5.05)
    # only the node whose friction fell by more than 1 % counts (9.95 is a 0.5 % drop)
    assert vibration_length(pre, avg, np.array([0.5, 1.0, 1.0, 0.5])) == 0.5


def test_static_to_dynamic_rule():
    """Σ over the zone of static friction − mean |friction| − mean |viscous| (by hand)."""
    pre = np.array([0.0, 10.0, 10.0, 10.0, 10.0])
    avg = np.array([0.0, 10.0, 9.95, 5.0, 2.0])
    mag = np.array([0.0, 10.0, 9.95, 7.0, 9.0])
    static = np.array([0.0, 13.0, 13.0, 13.0, 13.0])
    visc = np.array([0.0, 5.0, 5.0, 1.0, 0.5])
    # zone: nodes 3 and 4 (a drop above 1 %): (13 − 7 − 1) + (13 − 9 − 0.5)
    assert static_to_dynamic(static, pre, avg, mag, visc) == pytest.approx(8.5)
    assert static_to_dynamic(static, pre, avg, mag) == pytest.approx(10.0)
    assert static_to_dynamic(static, pre, pre, pre) == 0.0  # no zone, no relief


def test_both_readings_of_one_run_and_the_chosen_one():
    """One run gives both indices; ``index`` picks delta_wob. Against the arrays, by hand."""
    from dataclasses import replace

    ch = solver.straight_chain(
        600.0, 2.0, inclination=math.pi / 2, q=300.0, ea=EA, linear_mass=RHOA,
        tool_distance=100.0, tool_stiffness=5e8,
    )  # fmt: skip
    wf = WallFriction(model="stribeck", mu_c=0.2, mu_s=0.28, v_s=1e-3, delta=1.0)
    dr = solver.Drive(
        v_rop=V_ROP, wob=20e3, force_amplitude=5e3, frequency=16.0, excitation="study"
    )
    pb = solver.make_problem(ch, wf, dr, settle_time=1.0, averaging_cycles=16, contact="study")
    st, el = solver.simulate(pb)
    net = build_result(pb, st, el)
    sd = build_result(replace(pb, index="static_to_dynamic"), st, el)
    assert net.index == "net" and sd.index == "static_to_dynamic"
    assert net.indices == sd.indices
    assert net.delta_wob == net.indices["net_N"] == net.delta_wob_net
    assert sd.delta_wob == sd.indices["static_to_dynamic_N"]
    zone = (net.friction_pre > 0) & (net.friction_avg < 0.99 * net.friction_pre)
    assert zone.sum() > 10  # the tool moves a stretch of the string
    n_pre = pb.steady.normal_node
    by_hand = np.sum((0.28 * n_pre - net.friction_abs_avg)[zone])
    assert sd.delta_wob == pytest.approx(by_hand, rel=1e-12)
    # mean |f| ≥ |mean f|; μ_s > μ(v) in the zone, so the study's reading is positive (it
    # can exceed the net relief: it also counts μ_s − μ(ROP) of nodes that never reverse)
    assert np.all(net.friction_abs_avg >= np.abs(net.friction_avg) - 1e-9 * net.friction_pre)
    assert sd.delta_wob > 0 and net.delta_wob > 0
    with pytest.raises(ValueError, match="index must be one of"):
        build_result(replace(pb, index="gross"), st, el)
    assert INDICES == ("net", "static_to_dynamic")


def test_index_choices_of_the_cli_are_the_case_keys():
    from aotsim.case.settings import WOB_INDICES
    from aotsim.cli.common import INDEX_CHOICES

    assert INDEX_CHOICES == WOB_INDICES == INDICES


def test_wob_index_in_the_case_and_its_error(tmp_path):
    from aotsim.case import load_case
    from aotsim.errors import CaseError

    short = Path(__file__).with_name("data") / "short.toml"
    c = load_case(short)
    assert c.wob_index == "net" and c.to_dict()["wob"] == {"index": "net"}
    c2 = c.replace({"wob.index": "static_to_dynamic"})
    assert c2.wob_index == "static_to_dynamic"
    assert solver.problem_from_case(c2).index == "static_to_dynamic"
    bad = tmp_path / "bad.toml"
    bad.write_text(short.read_text() + '\n[wob]\nindex = "gross"\n')
    with pytest.raises(CaseError, match=r"wob\.index.*net, static_to_dynamic"):
        load_case(bad)


def test_7_coulomb_delta_wob_needs_velocity_reversal():
    """Below the sliding velocity the string never stops: friction and ΔWOB unchanged."""
    r_lo, amp_lo = _tool_run(500.0)
    r_hi, amp_hi = _tool_run(5000.0)
    assert amp_lo < V_ROP < amp_hi, f"tool velocity amplitudes {amp_lo:.4f}, {amp_hi:.4f} m/s"
    assert abs(r_lo.delta_wob) < 1e-6 * r_lo.friction_pre_total, (
        f"ΔWOB = {r_lo.delta_wob:.3e} N at amplitude {amp_lo:.4f} < v = {V_ROP} m/s"
    )
    assert r_lo.vibration_length == 0.0
    assert r_hi.delta_wob > 0.02 * r_hi.friction_pre_total, (
        f"ΔWOB = {r_hi.delta_wob:.1f} N at amplitude {amp_hi:.4f} > v = {V_ROP} m/s "
        f"(friction {r_hi.friction_pre_total:.0f} N)"
    )
    assert r_hi.vibration_length > 100.0, r_hi.vibration_length
    # displacement mode: the friction relief shows up as extra hook load
    gain = r_hi.hookload_avg - r_hi.hookload_pre
    assert abs(gain - r_hi.delta_wob) < 0.02 * r_hi.delta_wob, (gain, r_hi.delta_wob)


@pytest.mark.slow
def test_force_mode_wob_increase_matches_delta_wob_index():
    r, amp = _tool_run(10e3, mode="force")
    sim = r.delta_wob_simulated
    assert r.hookload_avg == pytest.approx(r.hookload_pre)
    assert sim > 0 and abs(sim - r.delta_wob) < 0.05 * r.delta_wob, (
        f"simulated WOB increase {sim:.1f} N vs ΔWOB index {r.delta_wob:.1f} N"
    )


def test_simresult_outputs(tmp_path):
    r, _ = _tool_run(2000.0)
    d = r.to_dict()
    keys = {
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
    assert keys <= set(d), keys - set(d)
    back = json.loads(json.dumps(r.to_dict(arrays=True)))  # strict JSON, and round-trips
    assert back["delta_wob_N"] == r.delta_wob and back["nodes"] == r.nodes
    assert back["indices"] == r.indices and back["index"] == "net"
    assert np.array_equal(back["friction_avg"], r.friction_avg)
    assert np.array_equal(back["signals"]["wob"], r.signals["wob"])
    assert len(back["t"]) == len(r.t) and back["window_s"] == list(r.window)
    df = r.to_pandas()
    assert {"hook_load", "wob", "bit_velocity", "excitation"} <= set(df.columns)
    assert len(df) == len(r.t) and np.all(np.diff(df.index.values) > 0)
    paths = r.save_plots(tmp_path)
    assert [p.name for p in paths] == ["profiles.png", "velocity_envelope.png", "histories.png"]
    assert all(p.stat().st_size > 1000 for p in paths)
    # in a notebook: one panel on an Axes, the data it shows are the result's
    ax = r.plot(kind="friction")
    assert np.allclose(ax.lines[1].get_ydata(), r.friction_avg / r.node_length)
    assert np.allclose(r.plot(kind="wob").lines[0].get_ydata(), r.signals["wob"] / 1e3)
    with pytest.raises(ValueError, match="kind must be one of"):
        r.plot(kind="nope")
    assert "ΔWOB" in r._repr_html_() and "<script" not in r._repr_html_()
    assert repr(r).startswith("SimResult(ΔWOB ") and len(repr(r)) < 200
    with pytest.raises(Exception):
        r.delta_wob = 0.0  # frozen


def test_averaging_window_is_steady_creep_and_convergence():
    """The window must wait until the lower string has stopped creeping ahead of the hook.

    After the friction relief the string below the tool slides faster than ROP
    until it has stretched to the new mean tension; while it creeps, the mean
    friction of the vibrating part is higher than in the steady state. The old
    fixed window (1.5 s on short.toml) sat in that transient: the bit at 3.3× ROP
    and ΔWOB 16.6 kN against 25.3 kN steady. The default steady rule must give
    the steady value and report the creep it saw.
    """
    from pathlib import Path

    from aotsim.case import load_case

    case = load_case(Path(__file__).parent / "data" / "short.toml")
    fixed = solver.run(case, steady_tol=None)
    ref = solver.run(case, steady_tol=None, settle_time=60.0)
    # the fixed windows keep the steady contact force: compare the rule with it frozen too
    # (the window rule: the run waits for a steady window; the default extrapolates)
    auto = solver.run(case, update_contact=False, steady_rule="window")
    assert abs(ref.creep) < 0.01, f"reference run still creeps at {ref.creep:+.3f}"
    assert fixed.creep > 1.0, f"fixed window creep {fixed.creep:+.3f} (expected the transient)"
    assert auto.settled and abs(auto.creep) < 0.1, (auto.settled, auto.creep)
    err = abs(auto.delta_wob - ref.delta_wob) / ref.delta_wob
    assert err < 0.015, (
        f"steady rule ΔWOB {auto.delta_wob:.0f} N (window {auto.window[0]:.2f} s, creep "
        f"{auto.creep:+.3f}) vs {ref.delta_wob:.0f} N after 60 s; fixed 1.5 s window gave "
        f"{fixed.delta_wob:.0f} N"
    )
    # the steady state: every node's mean velocity is ROP, so the hook load carries ΔWOB
    gain = ref.hookload_avg - ref.hookload_pre
    assert abs(gain - ref.delta_wob) < 0.01 * ref.delta_wob, (gain, ref.delta_wob)


def test_extrapolated_steady_rule_against_a_tight_reference():
    """The default rule extrapolates the creep of ΔWOB and stops early, within 1 % of the
    window rule run to steady_tol 0.001 (the reference), in at most 70 % of its time."""
    from pathlib import Path

    from aotsim.case import load_case

    case = load_case(Path(__file__).parent / "data" / "short.toml")
    for kw in ({}, {"update_contact": False}):
        fast = solver.run(case, **kw)
        ref = solver.run(case, steady_rule="window", steady_tol=0.001, max_settle_time=120, **kw)
        assert ref.settled and ref.steady_rule == "window" and abs(ref.creep) < 0.02, ref.creep
        assert fast.settled and fast.steady_rule == "extrapolated", (fast.steady_rule, kw)
        err = abs(fast.delta_wob - ref.delta_wob) / ref.delta_wob
        assert err < 0.01, (kw, fast.delta_wob, ref.delta_wob)
        assert fast.simulated_time <= 0.7 * ref.simulated_time, (
            fast.simulated_time,
            ref.simulated_time,
        )
        # the reported profile is the extrapolated one: ΔWOB is its sum
        assert fast.delta_wob == pytest.approx(
            float(np.sum(fast.friction_pre - fast.friction_avg)), rel=1e-12
        )
        # the extrapolation moved ΔWOB by the drift it reports, toward the reference
        assert fast.delta_wob - fast.delta_wob_window == pytest.approx(fast.drift, rel=1e-9)
        assert abs(fast.delta_wob - ref.delta_wob) < abs(fast.delta_wob_window - ref.delta_wob)
    with pytest.raises(ValueError, match="steady_rule"):
        solver.run(case, steady_rule="jump")


def test_creep_fit_recovers_an_exponential():
    from aotsim.solver.steady_rule import creep_estimate, creep_fit

    t = np.arange(10.0, 30.0, 0.625)
    d = 1e5 + 4e3 * np.exp(-(t - 10.0) / 8.0)
    c, a, tau, rms = creep_fit(t, d)
    assert c == pytest.approx(1e5, rel=2e-4) and tau == pytest.approx(8.0, rel=0.05)
    assert rms < 1e-3 * 4e3
    hist = [(ti, di, 0.0) for ti, di in zip(t, d)]
    est = creep_estimate(hist, 8, 0.625)
    assert est["value"] == pytest.approx(1e5, rel=2e-4)
    assert creep_estimate(hist[:12], 8, 0.625) is None  # too short a stretch to fit


def test_contact_force_follows_the_mean_tension_in_the_build():
    """N from each block's mean tension with the hook load held (default); frozen on request."""
    from pathlib import Path

    from aotsim.case import load_case
    from aotsim.hookload.static import contact_force

    case = load_case(Path(__file__).with_name("data") / "short.toml")
    on = solver.run(case)
    off = solver.run(case, update_contact=False)
    assert np.array_equal(off.normal_avg, off.normal)  # frozen
    assert not np.array_equal(on.normal_avg, on.normal) and on.delta_wob != off.delta_wob
    # the updated N is the contact force of the mean tension with the hook-load gain taken
    # off (the relief as WOB at a held hook load), each node from the link below it
    gain = on.hookload_avg - on.hookload_pre
    assert gain > 0.5 * on.delta_wob
    t_below = np.r_[on.tension_avg, -on.wob_avg] - gain
    ch = solver.problem_from_case(case).chain
    want = contact_force(t_below, ch.q, ch.inc, ch.dinc_ds, ch.dazi_ds, "soft_string")
    build = (on.s > 300.0) & (on.s < 570.0)
    assert np.max(np.abs(on.normal_avg - want)[build]) < 0.02 * np.max(want[build])
    # the build above the vibrating part keeps its contact: no relief from the hook-load gain
    naive = contact_force(t_below + gain, ch.q, ch.inc, ch.dinc_ds, ch.dazi_ds, "soft_string")
    assert np.max(np.abs(naive - on.normal)[build]) > 5 * np.max(
        np.abs(on.normal_avg - on.normal)[build & (on.s < 400.0)]
    )


def test_buckling_check_dawson_paslay_and_warning():
    from aotsim.hookload.buckling import critical_loads

    ch = solver.straight_chain(
        300.0, 2.0, inclination=math.pi / 2, ea=4e8, linear_mass=30.0, q=250.0, od=0.127
    )
    ch = solver.replace(
        ch,
        ei=np.full(ch.n - 1, 1.2e6),
        clearance=np.full(ch.n - 1, 0.0445),
        q_link=np.full(ch.n - 1, 250.0),
    )
    f_sin, f_hel = critical_loads(ch)
    dp = 2.0 * math.sqrt(1.2e6 * 250.0 / 0.0445)  # Dawson–Paslay, horizontal
    assert f_sin == pytest.approx(np.full(ch.n - 1, dp))
    assert f_hel == pytest.approx(math.sqrt(2.0) * f_sin)
    # a horizontal string pushed with 1.5x the sinusoidal load: warned
    pb = solver.make_problem(
        ch,
        WallFriction(model="coulomb", mu_c=0.0, mu_s=0.0),
        solver.Drive(v_rop=0.0, wob=1.5 * dp, frequency=16.0),
        settle_time=0.0,
        averaging_cycles=1,
        contact="study",
    )
    st, el = solver.simulate(pb)
    r = build_result(pb, st, el)
    assert r.buckling["before"]["sinusoidal"]["max_ratio"] == pytest.approx(1.5, rel=1e-6)
    assert r.buckling["before"]["helical"]["max_ratio"] < 1.1
    assert any("sinusoidal load (Dawson–Paslay)" in n for n in r.notes), r.notes
