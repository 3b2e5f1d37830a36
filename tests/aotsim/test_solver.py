"""Verification of the axial solver (issue 4, tests 1-6, 8, 9, 11) and the fast friction forms."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from aotfit.models.dynamic import dahl_step, lugre_step
from aotfit.models.fast import (
    dahl_step_np,
    fast_exp,
    fast_exp_neg,
    fast_exp_np,
    fast_log,
    lugre_step_np,
    stribeck1_mu_fast,
    stribeck_mu_fast,
    stribeck_mu_fast_np,
)
from aotfit.models.static import stribeck_kernel
from aotsim import solver
from aotsim.errors import CaseError, SimulationError, UnstableStepError
from aotsim.case.friction import WallFriction, from_parameter_set
from aotsim.solver.wob import build_result

ROOT = Path(__file__).resolve().parents[2]
JHW = ROOT / "datasets" / "wells" / "jhw-x.toml"
EA, RHOA = 4.0e8, 30.0
C = math.sqrt(EA / RHOA)
FRICTIONLESS = WallFriction(model="coulomb", mu_c=0.0, mu_s=0.0)


def _run(ch, wf, drive, backend="numba", u0=None, v0=None, observer=None, chunk=2000, **kw):
    pb = solver.make_problem(ch, wf, drive, **kw)
    st, el = solver.simulate(pb, backend, u0=u0, v0=v0, observer=observer, chunk=chunk)
    return pb, build_result(pb, st, el)


# ----------------------------------------------------------------------------- fast forms
def test_fast_forms_match_reference_kernels():
    x = np.linspace(-60, 60, 2001)
    e = np.array([fast_exp(a) for a in x])
    err = np.max(np.abs(e / np.exp(x) - 1))
    assert err < 1e-8, f"fast_exp relative error {err:.3g}"
    assert np.array_equal(fast_exp_np(x), e) or np.max(np.abs(fast_exp_np(x) / e - 1)) < 1e-15
    y = np.logspace(-10, 6, 2001)
    lerr = np.max(np.abs(np.array([fast_log(a) for a in y]) - np.log(y)))
    assert lerr < 1e-9, f"fast_log absolute error {lerr:.3g}"
    sp = np.concatenate([[0.0], np.logspace(-9, 1, 500)])
    for delta in (0.5, 1.0, 2.0, 3.3):
        ref = np.array([stribeck_kernel(a, 0.2, 0.35, 1e-3, delta) for a in sp])
        fst = np.array([stribeck_mu_fast(a, 0.2, 0.35, 1e-3, delta) for a in sp])
        rel = np.max(np.abs(fst / ref - 1))
        assert rel < 1e-6, f"stribeck_mu_fast delta={delta}: rel error {rel:.3g}"
        rel_np = np.max(np.abs(stribeck_mu_fast_np(sp, 0.2, 0.35, 1e-3, delta) / fst - 1))
        assert rel_np < 1e-14, f"numpy twin of stribeck_mu_fast differs by {rel_np:.3g}"
    one = np.array([stribeck1_mu_fast(a, 0.2, 0.35, 1e-3) for a in sp])
    ref1 = np.array([stribeck_kernel(a, 0.2, 0.35, 1e-3, 1.0) for a in sp])
    assert np.max(np.abs(one / ref1 - 1)) < 1e-6


def test_fast_exp_whole_range():
    # the magic-number rounding puts n + 1023 in the exponent field: check it over
    # the whole clamped range (negative and positive n) and the one-sided form
    x = np.linspace(-700.0, 700.0, 14001)
    e = np.array([fast_exp(a) for a in x])
    assert np.max(np.abs(e / np.exp(x) - 1)) < 1e-8
    assert np.max(np.abs(fast_exp_np(x) / e - 1)) < 1e-14
    neg = x[x <= 0]
    en = np.array([fast_exp_neg(a) for a in neg])
    assert np.max(np.abs(en / np.exp(neg) - 1)) < 1e-8
    assert 0 < fast_exp_neg(-1e5) < 1e-300 and 0 < fast_exp(-1e5) < 1e-300


def test_elementwise_dahl_lugre_match_kernels(rng):
    f = rng.uniform(-2, 2, 300)
    lv = rng.uniform(0.0, 2.0, 300)
    dx = rng.normal(0, 1e-5, 300)
    s0 = rng.uniform(1e4, 1e6, 300)
    for alpha in (0.5, 1.0, 2.0):
        ref = np.array([dahl_step(*a, alpha) for a in zip(f, lv, dx, s0)])
        got = dahl_step_np(f, lv, dx, s0, alpha)
        assert np.allclose(got, ref, rtol=1e-12, atol=1e-14), f"dahl alpha={alpha}"
    z = rng.normal(0, 1e-6, 300)
    ref = np.array([lugre_step(*a) for a in zip(z, lv, dx, s0)])
    assert np.allclose(lugre_step_np(z, lv, dx, s0), ref, rtol=1e-12, atol=1e-18)


# ----------------------------------------------------------------------------- 1: wave arrival
def test_1_step_arrives_after_L_over_c():
    L = 1000.0
    ch = solver.straight_chain(L, 1.0, q=0.0, ea=EA, linear_mass=RHOA)
    pb, r = _run(
        ch,
        FRICTIONLESS,
        solver.Drive(v_rop=0.01, wob=0.0, frequency=1.0),
        u0=np.zeros(ch.n),
        v0=np.r_[0.01, np.zeros(ch.n - 1)],
        settle_time=0.0,
        averaging_cycles=1,
        simulate_time=0.35,
        records_per_period=10**9,
    )
    t = r.t + pb.dt / 2  # velocities live at half steps
    vb = r.signals["bit_velocity"]
    k = int(np.argmax(vb > 0.01))  # free end: velocity doubles to 0.02 on arrival
    tc = t[k - 1] + (0.01 - vb[k - 1]) / (vb[k] - vb[k - 1]) * (t[k] - t[k - 1])
    err = tc / (L / C) - 1
    assert abs(err) < 5e-3, f"arrival {tc:.6f} s vs L/c = {L / C:.6f} s ({err:+.3%})"


# ----------------------------------------------------------------------------- 2: energy
def test_2_energy_constant_without_friction_and_damping():
    L, ds = 200.0, 2.0
    ch = solver.straight_chain(L, ds, q=0.0, ea=EA, linear_mass=RHOA)
    s = ch.s
    u0 = 1e-3 * np.sin(0.5 * math.pi * s / L) ** 3  # smooth, hook fixed
    transit = L / C
    energies = []

    def energy(st):
        u = st.U[1 : ch.n + 1]
        kin = 0.5 * np.sum(ch.mass * st.v**2)
        pot = 0.5 * np.sum(ch.k_right[:-1] * np.diff(u) ** 2)
        energies.append((kin, pot, st.v.copy(), u.copy()))

    pb, r = _run(
        ch,
        FRICTIONLESS,
        solver.Drive(v_rop=0.0, wob=0.0, frequency=1.0 / transit),
        u0=u0,
        v0=np.zeros(ch.n),
        observer=energy,
        chunk=1,
        settle_time=0.0,
        averaging_cycles=20,
    )
    # leapfrog's conserved energy: ½Σm·v(n-½)·v(n+½) + ½Σk·(ΔU(n))²
    e = []
    for (k0, p0, v0, u0_), (k1, p1, v1, u1) in zip(energies[:-1], energies[1:]):
        e.append(0.5 * np.sum(ch.mass * v0 * v1) + p0)
    e = np.array(e)
    drift = np.max(np.abs(e / e[0] - 1))
    assert r.simulated_time >= 20 * transit * 0.999
    # documented 7.8e-16 (docs/solver.md): round-off only; 1e-12 leaves four decades of margin
    # and fails on a leak of 1e-9 of the energy per run (a 0.05 % leak passed the old 1e-3)
    assert drift < 1e-12, f"energy drift {drift:.3g} over {r.simulated_time / transit:.1f} transits"


# ----------------------------------------------------------------------------- 3: hanging string
def test_3_vertical_hanging_string_matches_closed_form():
    L, ds, q = 1500.0, 5.0, 280.0
    ch = solver.straight_chain(L, ds, q=q, ea=EA, linear_mass=RHOA)
    pb, r = _run(
        ch,
        FRICTIONLESS,
        solver.Drive(v_rop=0.0, wob=0.0, frequency=2.0),
        settle_time=0.5,
        averaging_cycles=2,
    )
    s_mid = r.s_link
    t_exact = q * (L - s_mid)
    u_exact = q * (L * ch.s - ch.s**2 / 2) / EA
    t_err = np.max(np.abs(r.tension_pre - t_exact)) / np.max(t_exact)
    u_err = np.max(np.abs(pb.steady.u - u_exact)) / np.max(u_exact)
    # documented 1.4e-16 / 7e-16: the discrete steady state is the closed form to round-off
    assert t_err < 1e-12 and u_err < 1e-12, f"tension err {t_err:.2e}, displacement err {u_err:.2e}"
    # and it stays there: the steady state is an equilibrium of the dynamic scheme
    drift = np.max(np.abs(r.u_final - pb.steady.u)) / np.max(u_exact)
    t_avg_err = np.max(np.abs(r.tension_avg - t_exact)) / np.max(t_exact)
    assert drift < 1e-9 and t_avg_err < 1e-9, f"drift {drift:.2e}, mean tension err {t_avg_err:.2e}"


# ----------------------------------------------------------------------------- 4: sliding
def test_4_horizontal_sliding_coulomb_gradient_mu_q():
    L, ds, q, mu = 800.0, 4.0, 300.0, 0.3
    ch = solver.straight_chain(L, ds, inclination=math.pi / 2, q=q, ea=EA, linear_mass=RHOA)
    wf = WallFriction(model="coulomb", mu_c=mu, mu_s=mu)
    pb, r = _run(
        ch,
        wf,
        solver.Drive(v_rop=0.01, wob=10e3, frequency=2.0),
        settle_time=1.0,
        averaging_cycles=4,
        contact="study",
    )
    grad = np.diff(r.tension_avg) / np.diff(r.s_link)
    inner = grad[2:-2]
    err = np.max(np.abs(inner / (mu * q) - 1))
    # documented 4e-11 (docs/solver.md); 1e-8 keeps a margin of 250 and fails on a 1e-6 bias
    assert err < 1e-8, f"dT/ds in [{inner.min():.4f}, {inner.max():.4f}] vs mu*q = {mu * q}"
    assert abs(r.hookload_avg - (-10e3 - mu * q * L)) < 1e-8 * mu * q * L, (
        f"hook load {r.hookload_avg:.1f} N vs {-10e3 - mu * q * L:.1f} N"
    )


# ----------------------------------------------------------------------------- 5: refinement
@pytest.mark.slow
def test_5_refinement_cuts_error_about_four_times():
    """Smooth forced problem: hook driven by a slow sine, bit free, no friction.

    Exact: U(s,t) = A·sin(ωt)·cos(k(L−s))/cos(kL), k = ω/c (standing wave).
    """
    L, A, omega = 400.0, 1e-3, 2 * math.pi * 3.0
    kw = omega / C
    errs = []
    for ds in (8.0, 4.0, 2.0):
        ch = solver.straight_chain(L, ds, q=0.0, ea=EA, linear_mass=RHOA)
        shape = np.cos(kw * (L - ch.s)) / math.cos(kw * L)

        def u_ex(t, shape=shape):
            return A * math.sin(omega * t) * shape

        def v_ex(t, shape=shape):
            return A * omega * math.cos(omega * t) * shape

        pb = solver.make_problem(
            ch,
            FRICTIONLESS,
            solver.Drive(v_rop=0.0, wob=0.0, frequency=3.0),
            settle_time=0.0,
            averaging_cycles=3,
        )
        # drive the hook through the exact solution: run step by step via the numpy twin's layout
        consts, sc, ic, st = solver._arrays(pb)
        st.U[1 : ch.n + 1] = u_ex(0.0)
        st.v[:] = v_ex(0.5 * pb.dt)
        # the hook node is prescribed: we emulate U_h(t) by setting it after every step
        t_end = pb.n_steps
        for n in range(t_end):
            sc[6] = 0.0
            solver._kernel(
                st.U,
                st.Ub,
                st.v,
                st.fs,
                st.dv,
                st.g,
                *consts,
                sc,
                ic,
                n,
                1,
                st.rec,
                st.facc,
                st.faacc,
                st.vaacc,
                st.uacc,
                st.vmin,
                st.vmax,
                st.acc,
                st.status,
            )
            st.U[1] = u_ex((n + 1) * pb.dt)[0]
        err = np.max(np.abs(st.U[1 : ch.n + 1] - u_ex(t_end * pb.dt))) / A
        errs.append(err)
    r1, r2 = errs[0] / errs[1], errs[1] / errs[2]
    assert 3.0 < r1 < 5.5 and 3.0 < r2 < 5.5, f"errors {errs}, ratios {r1:.2f}, {r2:.2f}"


# ----------------------------------------------------------------------------- 6: no creep
@pytest.mark.parametrize(
    "wf",
    [
        WallFriction(model="coulomb", mu_c=0.7, mu_s=0.7),
        WallFriction(model="stribeck", mu_c=0.65, mu_s=0.8, v_s=1e-3, delta=1.0),
    ],
    ids=["coulomb", "stribeck"],
)
def test_6_static_friction_holds_string_on_slope(wf):
    """Slope 30° from horizontal (tan = 0.577 < mu): after an initial slide, no creep."""
    L, ds = 300.0, 2.0
    ch = solver.straight_chain(
        L, ds, inclination=math.radians(60.0), q=300.0, ea=EA, linear_mass=RHOA
    )
    dr = solver.Drive(
        v_rop=0.0, wob=0.0, frequency=1.0, mode="force", rock_stiffness=0.0, hook_load=0.0
    )
    pb, r = _run(
        ch,
        wf,
        dr,
        u0=np.zeros(ch.n),
        v0=np.full(ch.n, 2e-3),
        settle_time=1.0,
        averaging_cycles=10,
        contact="study",
    )
    t = r.t
    ub = r.signals["bit_displacement"]
    late = t >= 1.0
    drift = float(np.max(ub[late]) - np.min(ub[late]))
    assert r.simulated_time >= 11.0 - 1e-9
    assert drift < 1e-9, f"bit drifted {drift:.3e} m between t = 1 s and {t[-1]:.2f} s"
    assert np.all(r.v_final == 0.0), f"max |v| at the end {np.max(np.abs(r.v_final)):.3e}"


# ----------------------------------------------------------------------------- 8: tool balance
def _tool_case(
    f0,
    ds=2.0,
    v_rop=0.02,
    mu=0.25,
    backend="numba",
    mode="displacement",
    excitation="study",
    stiffness=5e8,
    tool_mass=0.0,
    tool_damping=0.0,
):
    L, q = 600.0, 300.0
    ch = solver.straight_chain(
        L,
        ds,
        inclination=math.pi / 2,
        q=q,
        ea=EA,
        linear_mass=RHOA,
        tool_distance=100.0,
        tool_stiffness=stiffness,
        tool_mass=tool_mass,
        tool_damping=tool_damping,
    )
    wf = WallFriction(model="coulomb", mu_c=mu, mu_s=mu)
    return _run(
        ch,
        wf,
        solver.Drive(
            v_rop=v_rop,
            wob=20e3,
            force_amplitude=f0,
            frequency=16.0,
            mode=mode,
            excitation=excitation,
        ),
        backend=backend,
        settle_time=1.0,
        averaging_cycles=16,
        contact="study",
    )


def _checked_residual(pb, check_shares=None, check_masses=None):
    """Run pb's kernel with the balance check told another reading / tool mass."""
    consts, sc, ic, s = solver._arrays(pb)
    if check_shares is not None:
        sc[22:24] = check_shares
    if check_masses is not None:
        sc[20:22] = check_masses
    solver._kernel(
        s.U, s.Ub, s.v, s.fs, s.dv, s.g, *consts, sc, ic, 0, pb.n_steps,
        s.rec, s.facc, s.faacc, s.vaacc, s.uacc, s.vmin, s.vmax, s.acc, s.status,
    )  # fmt: skip
    return float(s.acc[3])


@pytest.mark.parametrize("excitation", ["study", "pressure_pair"])
def test_8_force_balance_at_tool_and_zero_excitation(excitation):
    """EA·∂U/∂s at each face (from U) against K·gap ± F_e − m·a: holds, and can fail."""
    f0 = 10e3
    pb, r = _tool_case(f0, ds=1.0, excitation=excitation, stiffness=5e6, tool_mass=1000.0)
    tol = r.tool_balance_tolerance
    assert r.tool_balance_ok and r.tool_balance_residual < 0.1 * f0, (
        f"{excitation}: continuity misfit {r.tool_balance_residual:.1f} N (tolerance {tol:.0f} N)"
    )
    sig = r.signals
    up, lo, fe = sig["tool_force_upper"], sig["tool_force_lower"], sig["excitation"]
    if excitation == "study":  # F_u − F_d = F_e
        assert np.max(np.abs(up - lo - fe)) <= 1e-9 * f0
    else:  # force continuous across the tool, F_e in the spring law: F_u = F_d = K·gap − F_e
        assert np.max(np.abs(up - lo)) <= 1e-9 * f0
    # the check is independent of the update: told the other reading it fails by ~2 F_0,
    # told a massless tool it fails by the faces' m·a
    other = (-1.0, 1.0) if excitation == "study" else (1.0, 0.0)
    wrong = _checked_residual(pb, check_shares=other)
    assert wrong > 1.5 * f0 and wrong > 10 * tol, f"wrong reading misfit {wrong:.0f} N"
    massless = _checked_residual(pb, check_masses=(0.0, 0.0))
    assert massless > 3 * tol, f"tool mass left out: misfit {massless:.0f} N vs tolerance {tol:.0f}"
    # the misfit falls with the grid (half element's inertia, O(Δs))
    _, fine = _tool_case(f0, ds=0.5, excitation=excitation, stiffness=5e6, tool_mass=1000.0)
    assert fine.tool_balance_residual < 0.7 * r.tool_balance_residual
    pb0, r0 = _tool_case(0.0, excitation=excitation)
    assert abs(r0.delta_wob) < 1e-6 * r0.friction_pre_total, (
        f"ΔWOB = {r0.delta_wob:.3e} N with F_0 = 0 (friction {r0.friction_pre_total:.1f} N)"
    )
    assert r0.vibration_length == 0.0


def test_8_pressure_pair_needs_a_soft_tool():
    """An internal pair across a stiff spring is shorted: ΔWOB → 0 as K grows (study: not)."""
    soft = _tool_case(10e3, excitation="pressure_pair", stiffness=5e6)[1].delta_wob
    stiff = _tool_case(10e3, excitation="pressure_pair", stiffness=5e9)[1].delta_wob
    study = _tool_case(10e3, excitation="study", stiffness=5e9)[1].delta_wob
    assert soft > 0.05 * _tool_case(10e3)[1].friction_pre_total, soft
    assert abs(stiff) < 0.05 * soft and study > 0.5 * soft, (soft, stiff, study)


# ----------------------------------------------------------------------------- 9: twin
MODELS = {
    "coulomb": WallFriction(model="coulomb", mu_c=0.25, mu_s=0.25),
    "stribeck_d1": WallFriction(model="stribeck", mu_c=0.2, mu_s=0.3, v_s=5e-3, delta=1.0),
    "stribeck_d17": WallFriction(model="stribeck", mu_c=0.2, mu_s=0.3, v_s=5e-3, delta=1.7),
    "stribeck_d05": WallFriction(model="stribeck", mu_c=0.2, mu_s=0.3, v_s=5e-3, delta=0.5),
    "stribeck+viscous": WallFriction(
        model="stribeck+viscous", mu_c=0.2, mu_s=0.3, v_s=5e-3, c_v_per_n=0.5
    ),
    "dahl": WallFriction(model="coulomb+dahl", mu_c=0.25, mu_s=0.25, sigma0_per_n=2e4),
    "stribeck+dahl_a2": WallFriction(
        model="stribeck+dahl", mu_c=0.2, mu_s=0.3, v_s=5e-3, alpha=2.0, sigma0_per_n=2e4
    ),
    "lugre": WallFriction(
        model="stribeck+lugre", mu_c=0.2, mu_s=0.3, v_s=5e-3, sigma0_per_n=2e4, sigma1_per_n=0.05
    ),
    # the fast Dahl sweep's α ≠ 1 form on both sides of 1, with a table level (δ ≠ 1)
    "dahl_a0941": WallFriction(
        model="coulomb+dahl", mu_c=0.22, mu_s=0.22, alpha=0.941, sigma0_per_n=2e4
    ),
    "stribeck_d14+dahl_a05": WallFriction(
        model="stribeck+dahl", mu_c=0.2, mu_s=0.3, v_s=5e-3, delta=1.4, alpha=0.5, sigma0_per_n=2e4
    ),
}


# coulomb has no separate fast form: its exact path is the only one; every law also
# runs on a chain whose upper 40 % is vertical (no contact: the kernel's contact-free
# lead, static_sweeps._free, on the static and the fast dynamic paths)
_KERNEL_CASES = [
    (n, f, lead)
    for n in MODELS
    for f in (True, False)
    if f or MODELS[n].level_id != 0
    for lead in (0.0, 0.4)
]


@pytest.mark.parametrize(
    "name,fast,lead",
    _KERNEL_CASES,
    ids=[
        f"{n}-{'fast' if f else 'exact'}{'-vertical_lead' if lead else ''}"
        for n, f, lead in _KERNEL_CASES
    ],
)
def test_9_kernel_equals_numpy_twin(name, fast, lead):
    wf = MODELS[name]
    outs = {}
    for mode in ("displacement", "force"):
        # displacement mode: the study's reading, a stiff massless tool; force mode: a
        # shock tool with mass and a dashpot, driven by a pressure pair
        shock = mode == "force"
        ch = solver.straight_chain(
            120.0,
            2.0,
            inclination=math.radians(80),
            q=300.0,
            ea=EA,
            linear_mass=RHOA,
            tool_distance=40.0,
            tool_stiffness=5e6 if shock else 5e8,
            tool_mass=300.0 if shock else 0.0,
            tool_damping=2e4 if shock else 0.0,
            shear_coefficient=20.0,
        )
        if lead:
            top = np.arange(ch.n) < lead * ch.n
            ch = replace(ch, inc=np.where(top, 0.0, ch.inc), dinc_ds=np.where(top, 0.0, ch.dinc_ds))
        dr = solver.Drive(
            v_rop=0.01,
            wob=5e3,
            force_amplitude=8e3,
            frequency=16.0,
            mode=mode,
            flow_velocity=-0.5,
            rock_stiffness=1e7,
            excitation="study" if mode == "displacement" else "pressure_pair",
        )
        for backend in ("numba", "numpy"):
            pb = solver.make_problem(
                ch, wf, dr, settle_time=0.1, averaging_cycles=3, fast=fast, contact="soft_string"
            )
            if lead:  # the lead has no contact, the rest has
                nl = pb.steady.normal_node
                assert np.all(nl[top] == 0.0) and np.all(nl[~top] > 0.0), nl
            st, _ = solver.simulate(pb, backend)
            outs[mode, backend] = build_result(pb, st, 1.0)
        a, b = outs[mode, "numba"], outs[mode, "numpy"]
        for key in (
            "u_final",
            "v_final",
            "friction_avg",
            "friction_abs_avg",
            "v_max",
            "tension_avg",
        ):
            x, y = getattr(a, key), getattr(b, key)
            rel = np.max(np.abs(x - y)) / max(np.max(np.abs(y)), 1e-30)
            assert rel < 1e-9, f"{name}/{mode}: {key} differs by {rel:.3e} (relative)"
        for key, x in a.signals.items():
            y = b.signals[key]
            rel = np.max(np.abs(x - y)) / max(np.max(np.abs(y)), 1e-30)
            assert rel < 1e-9, f"{name}/{mode}: signal {key} differs by {rel:.3e}"
        assert abs(a.delta_wob - b.delta_wob) <= 1e-9 * a.friction_pre_total
        for key in ("net_N", "static_to_dynamic_N"):  # both readings of the index
            assert abs(a.indices[key] - b.indices[key]) <= 1e-9 * a.friction_pre_total, key


# ----------------------------------------------------------------------------- 11: errors
def test_11_stability_limit_of_the_chain_brackets_the_blow_up():
    """The reported limit is the chain's own: 0.999× runs 10 s, 1.001× blows up."""
    from aotsim.case import load_case

    case = load_case(JHW)
    pb = solver.problem_from_case(case)
    # the study's Δt = 1.25e-4 s at Δs = 0.6 m runs on the study's string (5 in over 6.5 in pipe)
    assert pb.dt == 1.25e-4 and pb.dt < pb.dt_max, (pb.dt, pb.limit)
    assert "highest mode of the chain" in pb.limit and "oscillator spring" in pb.limit
    assert pb.dt_max > pb.chain.ds / pb.chain.steel_wave_speed  # tool joints add mass
    lim = pb.dt_max
    below = solver.problem_from_case(
        case, dt=0.999 * lim, steady_tol=None, settle_time=10.0, averaging_cycles=4
    )
    st, _ = solver.simulate(below)
    assert below.n_steps * below.dt >= 10.0 and np.all(np.abs(st.v) < 5.0)
    above = solver.replace(below, dt=1.001 * lim)  # past the check, on purpose
    with pytest.raises(SimulationError, match="blow-up"):
        solver.simulate(above)
    with pytest.raises(UnstableStepError, match="highest mode") as exc:
        solver.problem_from_case(case, dt=1.001 * lim)
    assert exc.value.dt_max == pytest.approx(lim)


def test_11_case_and_params_errors(tmp_path):
    from aotsim.case import load_case

    bad = tmp_path / "bad.toml"
    bad.write_text(JHW.read_text().replace("[numerics]\n", "[numerics]\nds_typo = 1\n"))
    with pytest.raises(CaseError) as exc:
        load_case(bad)
    assert "ds_typo" in str(exc.value)
    with pytest.raises(CaseError, match="n_ref"):
        from_parameter_set({"model": "stribeck+dahl", "params": {"sigma0": {"value": 1e5}}})
    with pytest.raises(CaseError, match="rate_state"):
        from_parameter_set({"model": "coulomb+rate_state", "params": {}})
    wf = from_parameter_set(
        {
            "model": "stribeck+dahl",
            "params": {"mu_c": 0.2, "sigma0": 2e5},
            "constants": {"n_ref": 100.0},
        }
    )
    assert wf.sigma0_per_n == pytest.approx(2e3), wf  # sigma0_wall = sigma0_lab·N/N_lab


def test_blow_up_is_reported_with_step_and_node():
    ch = solver.straight_chain(100.0, 2.0, q=0.0, ea=EA, linear_mass=RHOA)
    pb = solver.make_problem(
        ch,
        FRICTIONLESS,
        solver.Drive(v_rop=0.0, wob=0.0, frequency=10.0),
        settle_time=0.0,
        averaging_cycles=2,
    )
    bad = solver.replace(pb, dt=pb.dt_max * 1.5)  # bypass the check on purpose
    u0 = 1e-6 * np.sin(np.arange(ch.n) * 3.0)
    found = {}
    for backend in ("numba", "numpy"):
        with pytest.raises(SimulationError) as exc:
            solver.simulate(bad, backend, u0=u0)
        e = exc.value
        # a step inside the run, a node of the chain, the time of that step, all in the message
        assert 0 < e.step < bad.n_steps and 0 <= e.node < ch.n, str(e)
        assert e.time == pytest.approx(e.step * bad.dt, rel=1e-12)
        assert f"step {e.step}" in str(e) and f"node {e.node}" in str(e), str(e)
        found[backend] = (e.step, e.node)
    # the numpy twin finds the same step and node (the scan runs every check_every steps)
    assert found["numba"] == found["numpy"], found
    assert found["numba"][0] % bad.check_every == 0, found


def test_window_range_selects_equal_the_conditional_expressions():
    """static_sweeps._lower / _higher (the window's running min/max, through a freeze) pick what
    ``x if x < y else y`` / ``x if x > y else y`` pick, signed zeros, infinities, NaN included."""
    from numba import njit

    from aotsim.solver.static_sweeps import _higher, _lower

    @njit
    def picks(x, y, lo, hi):
        for i in range(x.size):
            lo[i] = _lower(x[i], y[i])
            hi[i] = _higher(x[i], y[i])

    special = np.array([0.0, -0.0, 1.0, -1.0, np.inf, -np.inf, np.nan, 5e-324])
    x, y = (a.ravel() for a in np.meshgrid(special, special))
    lo, hi = np.empty_like(x), np.empty_like(x)
    picks(x, y, lo, hi)
    want_lo = np.array([a if a < b else b for a, b in zip(x, y)])
    want_hi = np.array([a if a > b else b for a, b in zip(x, y)])
    as_bits = np.int64
    assert np.array_equal(lo.view(as_bits), want_lo.view(as_bits))
    assert np.array_equal(hi.view(as_bits), want_hi.view(as_bits))
