"""Contract tests of the friction-model library: every term, kernel = reference."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from aotfit.errors import ModelSpecError
from aotfit.models import Series, all_terms, parse_spec
from aotfit.models import dynamic, ratestate, static
from aotfit.models.base import ParamSpec, Term
from aotfit.models.registry import register

BUILTIN = [t.name for t in all_terms() if t.builtin]


def _series(rng, n=3000, segments=2, varying_load=True):
    segs = []
    for i in range(segments):
        t = np.cumsum(rng.uniform(0.5e-3, 1.5e-3, n))
        v = 4e-3 * np.sin(2 * np.pi * (0.7 + i) * t) + 1e-3 * rng.standard_normal(n) * 0.05
        normal = 40.0 + (10.0 * np.sin(t) if varying_load else 0.0)
        segs.append((t, v, normal))
    return Series.from_segments(segs)


def _spec_with(term):
    if term.name in ratestate.COMPANIONS:
        return f"stribeck+rate_state+{term.name}"
    if term.role == "level":
        return term.name
    if term.role == "dynamics":
        return f"stribeck+{term.name}"
    return f"stribeck+{term.name}"


class TestEveryTerm:
    """The shared contract each built-in term must meet."""

    @pytest.mark.parametrize("name", BUILTIN)
    def test_kernel_engine_equals_numpy_reference(self, name, rng):
        term = next(t for t in all_terms() if t.name == name)
        model = parse_spec(_spec_with(term))
        series = _series(rng)
        for _ in range(5):
            vals = model.random_values(rng)
            fast = model.evaluate(vals, series)
            ref = model.evaluate_reference(vals, series)
            scale = max(np.max(np.abs(ref)), 1e-300)
            assert np.max(np.abs(fast - ref)) <= 1e-9 * scale, (name, vals)

    @pytest.mark.parametrize("name", BUILTIN)
    def test_params_documented_and_json_round_trip(self, name):
        term = next(t for t in all_terms() if t.name == name)
        assert term.summary and term.doc
        for p in term.params:
            assert p.unit and p.doc and p.lower <= p.default <= p.upper
            back = json.loads(json.dumps(p.to_dict()))
            assert ParamSpec(**back) == p

    @pytest.mark.parametrize("name", ["coulomb", "stribeck", "viscous", "load_exponent", "drift"])
    def test_static_odd_in_velocity(self, name, rng):
        model = parse_spec(_spec_with(next(t for t in all_terms() if t.name == name)))
        vals = model.random_values(rng)
        t = np.linspace(0, 10, 500)
        v = np.linspace(-5e-3, 5e-3, 500)
        f_pos = model.evaluate(vals, Series.from_segments([(t, v, 40.0)], v_eps=1e-6))
        f_neg = model.evaluate(vals, Series.from_segments([(t, -v, 40.0)], v_eps=1e-6))
        np.testing.assert_allclose(f_pos, -f_neg, rtol=1e-12, atol=1e-12)

    @pytest.mark.parametrize("name", ["coulomb", "stribeck", "asymmetry", "drift", "dahl", "lugre"])
    def test_bounded_by_level(self, name, rng):
        """|F| never exceeds the largest level the parameters allow (no additive terms)."""
        model = parse_spec(_spec_with(next(t for t in all_terms() if t.name == name)))
        series = _series(rng, varying_load=False)
        for _ in range(5):
            vals = model.random_values(rng)
            if "sigma1" in vals:
                vals["sigma1"] = 0.0
            f = model.evaluate(vals, series)
            mu_max = max(vals.get("mu_s", 0), vals["mu_c"]) + abs(vals.get("d_mu", 0))
            bound = mu_max * 50.0 * (1 + abs(vals.get("k_asym", 0)))
            assert np.all(np.abs(f) <= bound * (1 + 1e-9))


def test_scalar_kernels_equal_references(rng):
    speed = np.abs(rng.normal(0, 5e-3, 200))
    for s in speed:
        assert static.stribeck_kernel(s, 0.2, 0.35, 1e-3, 1.3) == pytest.approx(
            static.stribeck_ref(np.array([s]), dict(mu_c=0.2, mu_s=0.35, v_s=1e-3, delta=1.3))[0],
            rel=1e-13,
        )
    for alpha in (0.5, 1.0, 2.2):
        for _ in range(50):
            f, lvl, dx = rng.uniform(-10, 10), rng.uniform(1, 10), rng.normal(0, 1e-4)
            assert dynamic.dahl_step(f, lvl, dx, 1e5, alpha) == pytest.approx(
                dynamic._dahl_step_ref(f, lvl, dx, 1e5, alpha), rel=1e-12, abs=1e-12
            )


@pytest.mark.parametrize("alpha", [0.6, 1.0, 1.8])
def test_dahl_scheme_matches_fine_ode_integration(alpha):
    """The exact-per-step Dahl update agrees with solve_ivp on the continuous ODE."""
    f_hz, amp, sigma0, lvl = 5.0, 1e-4, 3e5, 8.0
    t = np.linspace(0, 0.6, 1201)
    v = amp * 2 * np.pi * f_hz * np.cos(2 * np.pi * f_hz * t)
    model = parse_spec("coulomb+dahl")
    vals = dict(mu_c=lvl / 40.0, sigma0=sigma0, alpha=alpha)
    ours = model.evaluate(vals, Series.from_segments([(t, v, 40.0)]))

    def rhs(tt, y):
        vv = amp * 2 * np.pi * f_hz * np.cos(2 * np.pi * f_hz * tt)
        u = 1 - y[0] / (lvl * np.sign(vv)) if vv != 0 else 0.0
        return [sigma0 * abs(u) ** alpha * np.sign(u) * vv]

    sol = solve_ivp(rhs, (0, t[-1]), [lvl], t_eval=t, rtol=1e-10, atol=1e-10, max_step=1e-4)
    err = np.max(np.abs(ours - sol.y[0])) / lvl
    assert err < 2e-3, f"Dahl step vs solve_ivp: max error {err:.2e} of the level"


def test_lugre_and_aging_law_match_fine_integration():
    t = np.linspace(0, 2.0, 4001)
    v = 2e-3 * np.sin(2 * np.pi * 1.0 * t)
    model = parse_spec("coulomb+rate_state+lugre")
    vals = dict(mu_c=0.3, a=0.01, b=0.015, d_c=2e-5, sigma0=2e4, sigma1=0.0)
    series = Series.from_segments([(t, v, 40.0)])
    ours = model.evaluate(vals, series)

    v_eps = series.v_eps
    vs = series.v_star  # the reference velocity: the median sliding speed

    def vel(tt):
        return 2e-3 * np.sin(2 * np.pi * tt)

    def rhs(tt, y):
        z, theta = y
        vv = vel(tt)
        sp = max(abs(vv), v_eps)
        mu = 0.3 + 0.01 * np.log(sp / vs) + 0.015 * np.log(vs * theta / 2e-5)
        lvl = mu * 40.0
        return [vv - 2e4 * abs(vv) * z / lvl, 1 - abs(vv) * theta / 2e-5]

    theta0 = 2e-5 / max(abs(v[0]), v_eps)
    mu0 = 0.3 + 0.01 * np.log(max(abs(v[0]), v_eps) / vs) + 0.015 * np.log(vs * theta0 / 2e-5)
    sol = solve_ivp(
        rhs,
        (0, t[-1]),
        [0.0 * mu0, theta0],
        t_eval=t,
        method="LSODA",
        rtol=1e-9,
        atol=[1e-12, 1e-9],
        max_step=2e-4,
    )
    ref = 2e4 * sol.y[0]
    err = np.max(np.abs(ours[200:] - ref[200:])) / 12.0
    assert err < 1e-2, f"LuGre+aging vs LSODA: max error {err:.2e} of the level"


class TestSpecGrammar:
    def test_canonical_order_and_implied_coulomb(self):
        assert parse_spec("viscous + stribeck").spec == "stribeck+viscous"
        assert parse_spec("dahl").spec == "coulomb+dahl"
        assert parse_spec("OFFSET+Coulomb").spec == "coulomb+offset"

    @pytest.mark.parametrize(
        "bad,msg",
        [
            ("", "empty"),
            ("stribeck+", "empty term"),
            ("stribeck+coulomb", "one level"),
            ("dahl+lugre", "one dynamics"),
            ("viscous+viscous", "twice"),
            ("frobnicate", "unknown term"),
            ("stribeck*viscous", "not a term name"),
            ("__import__('os')", "not a term name"),
        ],
    )
    def test_bad_specs(self, bad, msg):
        with pytest.raises(ModelSpecError, match=msg):
            parse_spec(bad)

    def test_plus_replaces_level_and_dynamics(self):
        m = parse_spec("coulomb+dahl+viscous")
        assert m.plus("stribeck").spec == "stribeck+dahl+viscous"
        assert m.plus("lugre").spec == "coulomb+lugre+viscous"
        assert m.plus("offset").spec == "coulomb+dahl+viscous+offset"


def test_user_term_registers_and_evaluates(tmp_path, rng):
    path = tmp_path / "my_terms.py"
    path.write_text(
        "import numpy as np\n"
        "from aotfit.models import Term, ParamSpec\n"
        "def ref(ctx, p):\n"
        "    return p['c_q'] * ctx.v * np.abs(ctx.v)\n"
        "QUADRATIC = Term(name='quadratic_drag', role='additive',\n"
        "    params=(ParamSpec('c_q', 'N·s²/m²', 0.0, 0.0, 1e7, force_scaled=True, doc='drag'),),\n"
        "    reference=ref, summary='F -> F + c_q·v·|v|', doc='quadratic drag')\n"
    )
    from aotfit.models import load_user_terms

    (term,) = load_user_terms(path)
    model = parse_spec("stribeck+quadratic_drag")
    assert not model.builtin
    series = _series(rng)
    vals = dict(mu_c=0.2, mu_s=0.3, v_s=1e-3, delta=1.0, c_q=1e5)
    f = model.evaluate(vals, series)
    f0 = parse_spec("stribeck").evaluate(
        {k: vals[k] for k in ("mu_c", "mu_s", "v_s", "delta")}, series
    )
    np.testing.assert_allclose(f - f0, 1e5 * series.v * np.abs(series.v), rtol=1e-10, atol=1e-12)
    # sse_batch works on the numpy path too
    P = np.array([model.vector(vals)] * 3)
    sse = model.sse_batch(P, series, f, np.ones_like(f))
    np.testing.assert_allclose(sse, 0.0, atol=1e-18)


def test_builtin_names_cannot_be_taken():
    t = Term(name="stribeck", role="additive", params=(), reference=lambda ctx, p: 0 * ctx.v)
    with pytest.raises(ModelSpecError, match="already registered"):
        register(t)


def test_reversal_between_two_samples_still_reverses_dynamic_states():
    """Coarse sampling (a reversal inside one step) agrees with a fine integration."""
    import dataclasses

    fine_t = np.linspace(0, 2.0, 40001)
    coarse_t = fine_t[::400]  # 50 samples per second, like a slow tribometer channel
    model = parse_spec("coulomb+dahl")
    vals = dict(mu_c=0.25, sigma0=5e6, alpha=1.0)  # pre-sliding 2 µm: far below one step's slip

    def run(t, split=True):
        s = np.sin(2 * np.pi * 1.3 * t + 0.3)  # reciprocating: reversals shorter than a step
        v = 5e-3 * s / np.sqrt(s**2 + 0.02**2)
        s = Series.from_segments([(t, v, 40.0)])
        if not split:
            s = dataclasses.replace(s, dx_after=np.zeros_like(s.dx))
        return model.evaluate(vals, s), model.evaluate_reference(vals, s)

    fine, _ = run(fine_t)
    coarse, coarse_ref = run(coarse_t)
    np.testing.assert_allclose(coarse, coarse_ref, rtol=1e-12, atol=1e-12)
    err = np.max(np.abs(coarse - fine[::400])) / 10.0
    unsplit, _ = run(coarse_t, split=False)
    err_unsplit = np.max(np.abs(unsplit - fine[::400])) / 10.0
    assert err < 0.1, f"split slips: max error {err:.3f} of the level"
    assert err_unsplit > 1.5, f"the trapezoid alone reverses late here ({err_unsplit:.3f})"


# --------------------------------------------------------------------------- replicate, start state
@pytest.mark.parametrize("spec", ["stribeck+replicate", "stribeck+replicate+dahl+viscous"])
def test_replicate_kernel_equals_reference_and_averages_to_one(spec, rng):
    series = _series(rng, segments=3)
    model = parse_spec(spec).bound(3)
    assert [n for n in model.names if n.startswith("rep_")] == ["rep_1", "rep_2"]
    for _ in range(5):
        vals = model.random_values(rng)
        fast = model.evaluate(vals, series)
        ref = model.evaluate_reference(vals, series)
        assert np.max(np.abs(fast - ref)) <= 1e-9 * np.max(np.abs(ref))
    # deviations of +5 % and -2 %: the third log carries -3 %, relative to the shared law
    base = parse_spec(spec.replace("+replicate", ""))
    vals = base.random_values(rng)
    f0 = base.evaluate(vals, series)
    f = model.evaluate({**vals, "rep_1": 0.05, "rep_2": -0.02}, series)
    checked = 0
    for g, e in enumerate((0.05, -0.02, -0.03)):
        m = series.group == g
        # the deviation scales the level L (mu_c, mu_s), which Dahl follows; an additive
        # viscous term is not scaled: the base law with this log's levels scaled is the same
        scaled = {**vals, "mu_c": vals["mu_c"] * (1 + e), "mu_s": vals["mu_s"] * (1 + e)}
        np.testing.assert_allclose(f[m], base.evaluate(scaled, series)[m], rtol=1e-9, atol=1e-12)
        if "dahl" not in spec and "viscous" not in spec:
            np.testing.assert_allclose(f[m], f0[m] * (1 + e), rtol=1e-12)
        checked += int(m.sum())
    assert checked == len(series)  # every log's samples were compared
    assert model.bound(1).names == base.names


def test_replicate_groups_survive_subsets(rng):
    series = _series(rng, segments=3, n=500)
    mask = np.ones(len(series), dtype=bool)
    mask[100:200] = False
    sub = series.subset(mask)
    np.testing.assert_array_equal(sub.group, series.group[mask])
    assert len(sub.starts) - 1 == 4  # the first log is cut in two


@pytest.mark.parametrize("spec", ["coulomb+dahl", "stribeck+dahl+viscous+offset", "stribeck+lugre"])
def test_start_force_sets_the_initial_state(spec, rng):
    """A log that starts from rest (F = 0) starts the state there, in kernel and reference."""
    t = np.linspace(0, 0.3, 601)
    v = 2e-4 * 2 * np.pi * 10 * np.cos(2 * np.pi * 10 * t)
    model = parse_spec(spec)
    vals = model.random_values(rng) | {"sigma0": 2e5, "mu_c": 0.3}
    vals.update({k: x for k, x in {"f0": 1.0, "c_v": 10.0, "sigma1": 0.0}.items() if k in vals})
    series = Series.from_segments([(t, v, 40.0)], f_start=[0.0])
    fast = model.evaluate(vals, series)
    ref = model.evaluate_reference(vals, series)
    assert np.max(np.abs(fast - ref)) <= 1e-9 * np.max(np.abs(ref))
    assert abs(fast[0]) <= 1e-9 * np.max(np.abs(fast))
    sliding = model.evaluate(vals, Series.from_segments([(t, v, 40.0)]))
    assert abs(sliding[0]) > 0.5 * np.max(np.abs(sliding))  # the old rule: start sliding


def test_dahl_from_rest_matches_fine_ode_integration():
    f_hz, amp, sigma0, lvl = 5.0, 1e-4, 3e5, 8.0
    t = np.linspace(0, 0.6, 1201)
    v = amp * 2 * np.pi * f_hz * np.cos(2 * np.pi * f_hz * t)
    model = parse_spec("coulomb+dahl")
    ours = model.evaluate(
        dict(mu_c=lvl / 40.0, sigma0=sigma0, alpha=1.0),
        Series.from_segments([(t, v, 40.0)], f_start=[0.0]),
    )

    def rhs(tt, y):
        vv = amp * 2 * np.pi * f_hz * np.cos(2 * np.pi * f_hz * tt)
        u = 1 - y[0] / (lvl * np.sign(vv)) if vv != 0 else 0.0
        return [sigma0 * abs(u) * np.sign(u) * vv]

    sol = solve_ivp(rhs, (0, t[-1]), [0.0], t_eval=t, rtol=1e-10, atol=1e-10, max_step=1e-4)
    assert np.max(np.abs(ours - sol.y[0])) / lvl < 2e-3


@pytest.mark.parametrize("spec", ["coulomb+dahl", "stribeck+dahl", "stribeck+lugre"])
@pytest.mark.parametrize("alpha", [0.05, 1.0, 2.5])
def test_state_follows_the_load_off_within_the_coulomb_bound(spec, alpha):
    """Unloading during sliding takes the friction with it, whatever the Dahl exponent.

    The normal force falls from 40 N to 0 over 20 ms while the specimen slides on at
    constant speed. Without the Coulomb bound a Dahl state with alpha < 1 would carry
    its old force on for a whole pre-sliding distance per newton; with it, |F| never
    exceeds 1.02 × the static limit mu_s·N (kernel and reference alike).
    """
    t = np.linspace(0.0, 0.2, 2001)
    v = np.full_like(t, 2e-3)
    normal = np.clip(40.0 * (0.12 - t) / 0.02, 0.0, 40.0)
    model = parse_spec(spec)
    vals = model.defaults() | {"mu_c": 0.3, "sigma0": 2e4}
    extra = {"mu_s": 0.4, "alpha": alpha, "sigma1": 0.0}
    vals.update({k: x for k, x in extra.items() if k in vals})
    series = Series.from_segments([(t, v, normal)])
    fast = model.evaluate(vals, series)
    ref = model.evaluate_reference(vals, series)
    np.testing.assert_allclose(fast, ref, rtol=1e-9, atol=1e-12)
    static_limit = max(vals["mu_c"], vals.get("mu_s", 0.0)) * normal
    assert np.all(np.abs(fast) <= 1.02 * static_limit + 1e-12)
    assert np.all(fast[t >= 0.12] == 0.0)  # no load, no friction
