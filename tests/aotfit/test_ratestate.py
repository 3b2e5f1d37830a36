"""Rate-and-state friction: laws, the spring-slider coupling and its integrator."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from aotfit.errors import ModelSpecError
from aotfit.models import Series, parse_spec
from aotfit.synth_rsf import SpringSlider, simulate


def _steps(vlp=(1e-6, 1e-5, 1e-6), dur=(40.0, 8.0, 60.0), dt=0.05):
    t, v = [], []
    t0 = 0.0
    for vv, d in zip(vlp, dur):
        tt = t0 + dt * np.arange(int(round(d / dt)))
        t.append(tt)
        v.append(np.full(tt.size, vv))
        t0 = tt[-1] + dt
    return np.concatenate(t), np.concatenate(v)


@pytest.mark.parametrize("law", ["aging", "slip"])
@pytest.mark.parametrize("d_c", [3e-6, 3e-5])
def test_spring_slider_matches_radau(law, d_c):
    """The Rosenbrock sub-stepping agrees with solve_ivp (Radau, rtol 1e-10) on the ODE."""
    truth = SpringSlider(a=0.008, b=0.011, d_c=d_c, k=2e3, mu0=0.6, v0=1e-6, law=law)
    sim = simulate(truth, (1e-6, 1e-5, 1e-6), (40.0, 8.0, 60.0), 0.05)
    t, x = sim["time"], sim["x_lp"]
    v = np.gradient(x, t)  # exact for the piecewise-linear load point except at the kinks
    v[1:] = np.diff(x) / np.diff(t)  # the mean of each step, as dx/dt of the series
    series = Series.from_segments([(t, v, 1.0)], stiffness=2e3, v_eps=1e-12)
    # the series' trapezoid slip is what the coupled step reads as v_lp·dt: rebuild it
    series = replace(
        series, dx=np.concatenate([[0.0], np.diff(x)]), dx_after=None, v_star=1e-6, stiffness=2e3
    )  # by name: a positional Series breaks when a field is added (the merge of issue 20 did)
    spec = "coulomb+rate_state" if law == "aging" else "coulomb+rate_state_slip"
    model = parse_spec(spec)
    ours = model.evaluate(dict(mu_c=0.6, a=0.008, b=0.011, d_c=d_c), series)
    err = np.max(np.abs(ours - sim["mu"]))
    assert err < 2e-5, f"{law}, d_c={d_c}: max |Δμ| {err:.2e}"
    assert np.ptp(sim["mu"]) > 0.01  # the transient is there to be matched


def test_stiff_case_is_stable_and_stiff_limit_is_uncoupled():
    """D_c = 10 nm at 10 µm/s (v/D_c = 1000 /s against 0.05 s steps): stable, and with a
    very stiff rig the coupled law equals the law against the load-point velocity."""
    t, v = _steps()
    vals = dict(mu_c=0.6, a=0.01, b=0.008, d_c=1e-8)
    model = parse_spec("coulomb+rate_state")
    free = model.evaluate(vals, Series.from_segments([(t, v, 1.0)]))
    stiff = model.evaluate(vals, Series.from_segments([(t, v, 1.0)], stiffness=1e9))
    assert np.all(np.isfinite(stiff))
    steady = np.abs(np.diff(v, prepend=v[0])) == 0
    np.testing.assert_allclose(stiff[steady], free[steady], atol=2e-4)


@pytest.mark.parametrize("spec", ["rate_state", "rate_state_slip"])
def test_steady_state_is_a_minus_b(spec):
    """Long after a tenfold step the level moves by (a − b − b2)·ln 10."""
    t, v = _steps(dur=(200.0, 100.0, 10.0))
    model = parse_spec(f"coulomb+{spec}+state2")
    vals = dict(mu_c=0.6, a=0.01, b=0.004, d_c=1e-5, b2=0.002, d_c2=1e-4)
    for k in (0.0, 3e3):
        mu = model.evaluate(vals, Series.from_segments([(t, v, 1.0)], stiffness=k))
        i_slow, i_fast = np.searchsorted(t, 199.0), np.searchsorted(t, 299.0)
        assert mu[i_fast] - mu[i_slow] == pytest.approx(
            (0.01 - 0.004 - 0.002) * np.log(10), rel=1e-3
        )


def test_direct_effect_without_coupling_is_a_ln_ratio():
    t, v = _steps(dt=0.01)
    model = parse_spec("coulomb+rate_state")
    mu = model.evaluate(
        dict(mu_c=0.6, a=0.01, b=0.008, d_c=1e-5), Series.from_segments([(t, v, 1.0)])
    )
    k = np.flatnonzero(np.diff(v) > 0)[0] + 1
    # one sample after the step the state has moved by |v|·dt/D_c = 0.01 of its way
    assert mu[k] - mu[k - 1] == pytest.approx(
        0.01 * np.log(10) - 0.008 * 0.01 * np.log(10), rel=0.02
    )


def test_slip_hardening_adds_h_times_slip():
    t, v = _steps(dur=(300.0, 60.0, 300.0))
    base = parse_spec("coulomb+rate_state")
    hard = parse_spec("coulomb+rate_state+slip_hardening")
    vals = dict(mu_c=0.6, a=0.01, b=0.008, d_c=1e-5)
    s = Series.from_segments([(t, v, 1.0)])
    diff = hard.evaluate({**vals, "h_slip": 50.0}, s) - base.evaluate(vals, s)
    slip = np.cumsum(np.abs(s.dx))
    np.testing.assert_allclose(diff, 50.0 * slip, rtol=1e-5)  # the smoothed sign: 1 - 5e-7


def test_companions_need_a_law():
    for name in ("state2", "rig_stiffness", "slip_hardening"):
        with pytest.raises(ModelSpecError, match="rate_state"):
            parse_spec(f"coulomb+{name}")
    with pytest.raises(ModelSpecError, match="both define"):
        parse_spec("rate_state+rate_state_slip")
    assert parse_spec("rate_state+rig_stiffness").without("rate_state").spec == "coulomb"


def test_fitted_stiffness_equals_given_stiffness():
    t, v = _steps()
    vals = dict(mu_c=0.6, a=0.01, b=0.012, d_c=2e-5)
    given = parse_spec("coulomb+rate_state").evaluate(
        vals, Series.from_segments([(t, v, 1.0)], stiffness=4e3)
    )
    fitted = parse_spec("coulomb+rate_state+rig_stiffness").evaluate(
        {**vals, "k_rig": 4e3}, Series.from_segments([(t, v, 1.0)])
    )
    np.testing.assert_array_equal(given, fitted)


def test_stiffness_comes_from_the_log_or_the_profile(tmp_path):
    from aotfit.data import prepare
    from aotfit.errors import FitInputError
    from aotfit.logs import ReadOptions, parse_log_text

    rows = "".join(f"{i},{i},0.5\n" for i in range(8))
    head = "time [s],displacement [um],friction_coefficient [-]\n"
    given = parse_log_text("# kind: shaker\n# stiffness [1/um]: 0.003\n" + head + rows)
    assert prepare([given]).series.stiffness == pytest.approx(3000.0)
    profile = tmp_path / "rig.toml"
    profile.write_text('name = "rig"\n[meta]\nstiffness = "0.002 1/um"\n', encoding="utf-8")
    from_profile = parse_log_text(
        "# kind: shaker\n" + head + rows, options=ReadOptions(profile=profile)
    )
    assert prepare([from_profile]).series.stiffness == pytest.approx(2000.0)
    none = parse_log_text("# kind: shaker\n" + head + rows)
    assert prepare([none]).series.stiffness == 0.0
    with pytest.raises(FitInputError, match="different rig stiffnesses"):
        prepare([given, from_profile])
