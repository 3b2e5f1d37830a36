"""Static soft-string hook load: analytic cases, welleng cross-check, field comparison."""

from __future__ import annotations

import dataclasses
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from aotsim.case import load_case
from aotsim.errors import CaseError
from aotsim.hookload.static import (
    compare_measured,
    contact_force,
    hookload_vs_depth,
    static_profile,
)
from aotsim.units import STANDARD_GRAVITY
from aotsim.case.well import tangents

ROOT = Path(__file__).resolve().parents[2]
JHW_X = ROOT / "datasets" / "wells" / "jhw-x.toml"
G = STANDARD_GRAVITY
BF = 1 - 1350 / 7850  # buoyancy factor of the bundled mud in steel
MODES = ("trip_in", "trip_out", "drilling")


def _straight_case(tmp_path: Path, inc_deg: float, mu: float = 0.0):
    (tmp_path / "s.csv").write_text(
        f"md [m],inc [deg],azi [deg]\n0,{inc_deg},30\n2000,{inc_deg},30\n"
    )
    case = load_case(JHW_X)
    return case.replace(
        {
            "well.survey": str(tmp_path / "s.csv"),
            "well.kickoff_depth": None,
            "well.build_rate": None,
            "well.target_inclination": None,
            "well.total_depth": None,
            "well.azimuth": None,
            "friction.params.mu_c": mu,
        }
    )


def test_vertical_no_friction_is_buoyed_weight(tmp_path):
    case = _straight_case(tmp_path, 0.0, mu=0.3)  # friction is irrelevant when vertical
    weight = G * BF * (200 * case.string.sections[0].linear_mass + 1800 * 32.6)
    for mode in MODES:
        prof = static_profile(case, mode)
        expected = weight - (50e3 if mode == "drilling" else 0.0)
        assert prof.hookload == pytest.approx(expected, rel=1e-12)
        assert np.allclose(prof.normal_force, 0.0)
    # Bit shallower than the collar length: only (part of) the collars hang.
    assert static_profile(case, "trip_in", depth=150).hookload == pytest.approx(
        G * BF * 150 * case.string.sections[0].linear_mass, rel=1e-12
    )


@pytest.mark.parametrize("contact", ["soft_string", "johancsik", "study"])
def test_straight_slant_hole_is_analytic(tmp_path, contact):
    theta, mu = math.radians(40.0), 0.3
    case = _straight_case(tmp_path, 40.0, mu)
    q = [G * BF * case.string.sections[0].linear_mass, G * BF * 32.6]
    lengths = [200.0, 1800.0]
    for mode, sign in (("trip_out", 1), ("trip_in", -1)):
        expected = sum(
            w * (math.cos(theta) + sign * mu * math.sin(theta)) * L for w, L in zip(q, lengths)
        )
        assert static_profile(case, mode, contact=contact).hookload == pytest.approx(
            expected, rel=1e-10
        )
    drilling = static_profile(case, "drilling", contact=contact)
    assert drilling.hookload == pytest.approx(
        sum(w * (math.cos(theta) - mu * math.sin(theta)) * L for w, L in zip(q, lengths)) - 50e3,
        rel=1e-10,
    )
    assert drilling.bit_force == -50e3
    # Profile: T(s) = q (cos θ - μ sin θ)(L - s) - WOB in the pipe.
    s = drilling.s
    in_dp = s < 1800
    analytic = (
        q[1] * (math.cos(theta) - mu * math.sin(theta)) * (1800 - s[in_dp])
        + q[0] * (math.cos(theta) - mu * math.sin(theta)) * 200
        - 50e3
    )
    assert np.allclose(drilling.tension[in_dp], analytic, rtol=1e-10)
    assert np.allclose(drilling.friction, -mu * drilling.q * math.sin(theta))


def test_contact_force_forms():
    t, q, inc = np.array([2e5, -1e5]), np.array([300.0, 300.0]), np.array([0.8, 0.8])
    dinc, dazi = np.array([3e-3, 3e-3]), np.array([1e-3, 1e-3])
    s = math.sin(0.8)
    assert contact_force(t, q, inc, dinc, dazi, "study") == pytest.approx(q * s)
    assert contact_force(t, q, inc, dinc, dazi, "johancsik") == pytest.approx(
        np.hypot(t * dazi * s, t * dinc + q * s)
    )
    assert contact_force(t, q, inc, dinc, dazi, "soft_string") == pytest.approx(
        np.hypot(t * dazi * s, t * dinc - q * s)
    )
    with pytest.raises(ValueError):
        contact_force(t, q, inc, dinc, dazi, "stiff")


def test_soft_string_is_the_cable_vector_balance():
    """N = |T dt/ds + q (e_z - (e_z·t) t)| for a build-and-turn arc, from tangents only."""
    from aotsim.case.well import Well

    well = Well.from_stations([0, 500, 900], [0, 0, 1.2], [0, 0, 2.0])
    n = well.nodes(0.5)
    t = tangents(n.inc, n.azi)
    dt = np.gradient(t, n.s, axis=0)
    ez = np.array([0.0, 0.0, 1.0])
    q = 400.0
    for tension in (3e5, -2e5):
        perp = ez - (t @ ez)[:, None] * t
        vector = np.linalg.norm(tension * dt + q * perp, axis=1)
        scalar = contact_force(tension, q, n.inc, n.dinc_ds, n.dazi_ds, "soft_string")
        inside = (n.s > 505) & (n.s < 895)
        assert np.allclose(scalar[inside], vector[inside], rtol=2e-4)


def test_grid_convergence_and_depth_sweep():
    case = load_case(JHW_X)
    fine = case.replace({"numerics.ds": 0.3})
    for mode in MODES:
        a, b = static_profile(case, mode).hookload, static_profile(fine, mode).hookload
        assert a == pytest.approx(b, rel=1e-5)
    sweep = hookload_vs_depth(case, [1000.0, 3000.0, 5520.0])
    assert set(sweep) == {"depth", *MODES}
    vertical = G * BF * (200 * case.string.sections[0].linear_mass + 800 * 32.6)
    assert sweep["trip_in"][0] == pytest.approx(vertical, rel=1e-12)
    assert sweep["drilling"][0] == pytest.approx(vertical - 50e3, rel=1e-12)
    assert sweep["trip_out"][2] == pytest.approx(static_profile(case, "trip_out").hookload)
    assert np.all(sweep["trip_out"] >= sweep["trip_in"])


def _welleng_hookloads(case, station_step: float = 10.0) -> dict[str, float]:
    """Hook loads from welleng's TorqueDrag for the case's survey, string and mud."""
    import welleng  # a test dependency (pyproject [test]): a missing install fails
    from welleng.torque_drag import TorqueDrag

    well = case.well
    md = np.unique(np.r_[np.arange(0.0, well.total_depth, station_step), well.md])
    sh = welleng.survey.SurveyHeader()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        survey = welleng.survey.Survey(
            md=md,
            inc=np.degrees(well.inclination(md)),
            azi=np.degrees(well.azimuth(md)),
            header=sh,
            deg=True,
        )
        td_md = well.total_depth
        bore = welleng.architecture.WellBore("hole", 0.0, td_md, method="top_down")
        bore.add_section(
            id=well.hole_diameter, bottom=td_md, coeff_friction_sliding=case.friction.mu
        )
        bha = welleng.architecture.BHA("string", 0.0, td_md)
        for k, sec in enumerate(case.string.sections):  # bottom up; the last fills to the top
            kw = dict(
                od=sec.od, id=sec.id, unit_weight=sec.linear_mass * G, density=sec.density / 1000.0
            )
            if k < len(case.string.sections) - 1:
                kw["length"] = sec.length
            bha.add_section(**kw)
        wob = case.operation.wob
        td = TorqueDrag(
            survey, bore, bha, fluid_density=case.fluid.density / 1000.0, wob=wob, tob=1.0
        )
    return {
        "trip_out": float(td.tension["pickup"][0]),
        "trip_in": float(td.tension["slackoff"][0]),
        "drilling": float(td.tension["sliding"][0]),
    }


@pytest.mark.parametrize("survey", ["jhw-x", "turning"])
def test_within_2_percent_of_welleng_torque_drag(survey):
    case = load_case(JHW_X)
    if survey == "turning":  # a second curve that drops and a survey-defined turn
        from aotsim.case.well import Well

        rows = [(0, 0, 0), (3020, 0, 0), (3560, 90, 0), (4200, 88, 40), (5520, 91, 75)]
        md, inc, azi = (np.array(c, float) for c in zip(*rows))
        well = Well.from_stations(md, np.radians(inc), np.radians(azi))
        case = dataclasses.replace(case, well=well)
    ref = _welleng_hookloads(case)
    for mode in MODES:
        ours = static_profile(case, mode, contact="johancsik").hookload
        assert ours == pytest.approx(ref[mode], rel=0.02), mode
        assert ours == pytest.approx(ref[mode], rel=0.005), mode  # in fact much closer


def test_soft_string_sign_in_the_build_lowers_the_jhw_x_hook_load():
    """The physically signed form relieves the build under tension (see hookload docs)."""
    case = load_case(JHW_X)
    for mode in MODES:
        physical = static_profile(case, mode).hookload
        literal = static_profile(case, mode, contact="johancsik").hookload
        assert physical < literal
        assert 0.03 < (literal - physical) / literal < 0.15


def test_compare_measured(tmp_path):
    case = load_case(JHW_X)
    depths = [2000.0, 4000.0, 5520.0]
    model = {m: hookload_vs_depth(case, depths, (m,))[m] for m in ("drilling", "trip_out")}
    errs = [2.0, -4.0, 1.0]
    lbf = 4.4482216152605
    lines = ["depth [ft], hookload [lbf], mode"]
    for d, m, e in zip(depths, model["drilling"], errs):
        lines.append(f"{d / 0.3048},{m / (1 + e / 100) / lbf},")
    lines.append(f"{5520 / 0.3048},{model['trip_out'][2] / 1.03 / lbf},trip_out")
    (tmp_path / "f.csv").write_text("\n".join(lines) + "\n")
    with pytest.raises(CaseError, match="blank mode"):  # no silent default (issue 9)
        compare_measured(case, tmp_path / "f.csv")
    out = compare_measured(case, tmp_path / "f.csv", default_mode="drilling")
    assert out["n"] == 4 and out["mode"] == ["drilling"] * 3 + ["trip_out"]
    assert out["error_pct"] == pytest.approx(errs + [3.0], rel=1e-9)
    assert out["max_abs_error_pct"] == pytest.approx(4.0)
    assert out["mean_abs_error_pct"] == pytest.approx(2.5)
    (tmp_path / "g.csv").write_text("depth,hookload\n2000,500\n")  # defaults m and kN
    g = compare_measured(case, tmp_path / "g.csv", default_mode="slack-off")
    assert g["measured"][0] == 500e3 and g["mode"] == ["trip_in"]
    (tmp_path / "bad.csv").write_text("depth,hookload,mode\n2000,500,pick-up\n3000,600,reaming\n")
    with pytest.raises(CaseError, match="mode") as info:
        compare_measured(case, tmp_path / "bad.csv")
    assert info.value.line == 3


def test_hook_loads_show_themselves_in_a_notebook():
    """hookload_vs_depth is still a mapping; it and a static profile draw their own data."""
    import matplotlib

    matplotlib.use("Agg")
    case = load_case(ROOT / "datasets" / "wells" / "jhw-x.toml", purpose="hookload")
    curves = hookload_vs_depth(case, [1000.0, 3000.0, 5520.0], ("trip_out", "drilling"))
    assert list(curves) == ["depth", "trip_out", "drilling"] and len(curves) == 3
    df = curves.to_pandas()
    assert list(df.columns) == ["depth [m]", "trip_out [N]", "drilling [N]"]
    assert np.array_equal(df["drilling [N]"], curves["drilling"])
    ax = curves.plot(measured={"depth": [3000.0], "measured": [9e5]})
    assert np.allclose(ax.lines[0].get_ydata(), curves["trip_out"] / 1e3)
    assert ax.lines[-1].get_label() == "measured"
    assert "trip_out [kN]" in curves._repr_html_() and "HookLoadCurves(3 depths" in repr(curves)
    prof = static_profile(case, "trip_out", None, 5520.0)
    assert prof.hookload == curves["trip_out"][-1]
    assert np.allclose(prof.plot().lines[0].get_ydata(), prof.tension / 1e3)
    assert list(prof.to_pandas()["tension [N]"]) == list(prof.tension)
    assert "hook load" in prof._repr_html_() and repr(prof).startswith("StaticProfile(trip_out")
