"""Case files: units, validation messages, overrides; string and fluid data."""

from __future__ import annotations

import math
import pickle
from pathlib import Path

import numpy as np
import pytest

from aotsim.case import Numerics, build_case, load_case
from aotsim.errors import CaseError, SimulationError, UnstableStepError
from aotsim.case.string import DrillString, Fluid, Section

ROOT = Path(__file__).resolve().parents[2]
JHW_X = ROOT / "datasets" / "wells" / "jhw-x.toml"

UNITS = """
name = "t"
[well]
kickoff_depth = "3020 m"
build_rate = "5 deg/(30 m)"
target_inclination = "90 deg"
total_depth = "5.52 km"
hole_diameter = "8.5 in"
[[string.sections]]
length = "200 m"
od = "6.5 in"
id = "2.75 in"
linear_mass = "135 kg/m"
youngs_modulus = "202 GPa"
[[string.sections]]
od = "5 in"
id = "4.276 in"
density = "7.85 g/cm^3"
youngs_modulus = "202e3 MPa"
[fluid]
density = "1.35 g/cm^3"
viscosity = "30 cP"
flow_velocity = "-1 m/s"
[operation]
rop = "14.25 m/h"
wob = "50 kN"
[oscillator]
distance_from_bit = "300 m"
stiffness = "1e5 kN/m"
force_amplitude = "30 kN"
frequency = "16 Hz"
[numerics]
ds = "60 cm"
settle_time = "5000 ms"
[friction]
params = { mu_c = 0.25 }
"""

SI = """
name = "t"
[well]
kickoff_depth = 3020
build_rate = {rate!r}
target_inclination = {inc!r}
total_depth = 5520.0000
hole_diameter = 0.2159
[[string.sections]]
length = 200
od = 0.1651
id = 0.06985
linear_mass = 135
youngs_modulus = 202e9
[[string.sections]]
od = 0.127
id = 0.1086104
density = 7850
youngs_modulus = 2.02e11
[fluid]
density = 1350
viscosity = 0.03
flow_velocity = -1.0
[operation]
rop = {rop!r}
wob = 50000
[oscillator]
distance_from_bit = 300
stiffness = 1e8
force_amplitude = 30000
frequency = 16
[numerics]
ds = 0.6
settle_time = 5
""".format(rate=math.radians(5) / 30, inc=math.pi / 2, rop=14.25 / 3600)


def _flatten(obj, prefix=""):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _flatten(v, f"{prefix}.{k}")
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            yield from _flatten(v, f"{prefix}[{i}]")
    else:
        yield prefix, obj


def _assert_same(a, b):
    fa, fb = dict(_flatten(a)), dict(_flatten(b))
    assert fa.keys() == fb.keys()
    for k in fa:
        if isinstance(fa[k], float) or isinstance(fb[k], float):
            assert fa[k] == pytest.approx(fb[k], rel=1e-9, abs=1e-9), k
        else:
            assert fa[k] == fb[k], k


def _case(tmp_path: Path, text: str, name: str = "case.toml"):
    path = tmp_path / name
    path.write_text(text)
    return load_case(path)


def test_unit_strings_and_si_numbers_give_the_same_case(tmp_path):
    a = _case(tmp_path, UNITS, "a.toml").to_dict()
    b = _case(tmp_path, SI, "b.toml").to_dict()
    a.pop("path"), b.pop("path")
    _assert_same(a, b)


def test_bundled_jhw_x():
    case = load_case(JHW_X)
    assert case.name == "JHW-X"
    assert case.well.total_depth == 5520
    assert case.well.inclination(3560.0) == pytest.approx(math.pi / 2)
    dp, lower = case.string.sections[-1], case.string.sections[0]
    # the study's string: 5 in drill pipe over 6.5 in drill pipe
    assert lower.od == pytest.approx(0.1651) and lower.length == 200
    assert dp.od == pytest.approx(0.127)
    assert dp.length == pytest.approx(5320) and case.string.total_length == pytest.approx(5520)
    for sec in (lower, dp):  # adjusted weight: steel body plus tool joints (≥ 10 % more)
        assert sec.linear_mass >= 1.1 * sec.density * sec.area, sec
    assert case.oscillator.excitation == "pressure_pair" and case.oscillator.tool_mass > 0
    assert case.numerics.dt == 1.25e-4  # the study's step
    assert case.operation.rop == pytest.approx(14.25 / 3600)
    assert case.operation.wob == 50e3 and case.operation.mode == "drilling"
    assert case.oscillator.frequency == 16 and case.oscillator.force_amplitude == 30e3
    assert case.fluid.density == pytest.approx(1350)
    assert case.numerics.ds == 0.6
    assert case.friction.mu == 0.25 and case.friction.contact == "soft_string"
    assert case.well.hole_diameter == pytest.approx(0.2159)


@pytest.mark.parametrize(
    ("old", "new", "key", "match"),
    [
        (
            'frequency = "16 Hz"',
            'frequncy = "16 Hz"',
            "oscillator.frequncy",
            "did you mean 'frequency'",
        ),
        ('frequency = "16 Hz"', 'frequency = "30 kN"', "oscillator.frequency", "dimension"),
        ('rop = "14.25 m/h"', "", "operation.rop", "required key missing"),
        (
            'target_inclination = "90 deg"',
            "target_inclination = 90",
            "well.target_inclination",
            "deg",
        ),
        (
            'density = "1.35 g/cm^3"',
            'density = "1.35 g/cm^3"\ncolour = 1',
            "fluid.colour",
            "unknown key",
        ),
        (
            "[numerics]",
            "[numerics]\naveraging_cycles = 2.5",
            "numerics.averaging_cycles",
            "integer",
        ),
        ('id = "2.75 in"', 'id = "7 in"', "string.sections[0]", "smaller than od"),
        ('length = "200 m"', "", "string.sections[0].length", "required"),
        ("[friction]", '[friction]\ncontact = "stiff"', "friction.contact", "soft_string"),
    ],
)
def test_case_errors_name_key_and_file(tmp_path, old, new, key, match):
    text = UNITS.replace(old, new, 1)
    assert text != UNITS
    with pytest.raises(CaseError, match=match) as info:
        _case(tmp_path, text)
    assert info.value.key == key
    assert str(tmp_path / "case.toml") in str(info.value) and key in str(info.value)


def test_bad_survey_names_survey_file_and_line(tmp_path):
    (tmp_path / "s.csv").write_text("md [m], inc [deg], azi [deg]\n0,0,0\n100,0,0\n100,3,0\n")
    text = UNITS.replace(
        'kickoff_depth = "3020 m"\nbuild_rate = "5 deg/(30 m)"\n'
        'target_inclination = "90 deg"\ntotal_depth = "5.52 km"\n',
        'survey = "s.csv"\n',
    )
    with pytest.raises(CaseError, match="increasing") as info:
        _case(tmp_path, text)
    assert info.value.file == str(tmp_path / "s.csv") and info.value.line == 4


def test_survey_and_sections_are_exclusive(tmp_path):
    text = UNITS.replace("[well]\n", '[well]\nsurvey = "s.csv"\n')
    with pytest.raises(CaseError, match="either survey") as info:
        _case(tmp_path, text)
    assert info.value.key.startswith("well.")


def test_survey_case(tmp_path):
    well = load_case(JHW_X).well
    rows = "\n".join(
        f"{m},{math.degrees(i)},{math.degrees(a)}" for m, i, a in zip(well.md, well.inc, well.azi)
    )
    (tmp_path / "s.csv").write_text("md [m], inc [deg], azi [deg]\n" + rows + "\n")
    text = UNITS.replace(
        'kickoff_depth = "3020 m"\nbuild_rate = "5 deg/(30 m)"\n'
        'target_inclination = "90 deg"\ntotal_depth = "5.52 km"\n',
        'survey = "s.csv"\n',
    )
    case = _case(tmp_path, text)
    assert np.allclose(case.well.tvd, well.tvd)
    assert case.well.source == str(tmp_path / "s.csv")


def test_invalid_toml(tmp_path):
    with pytest.raises(CaseError, match="invalid TOML"):
        _case(tmp_path, "[well\n")


def test_replace_builds_a_new_validated_case():
    case = load_case(JHW_X)
    new = case.replace({"oscillator.force_amplitude": 20e3})
    assert new.oscillator.force_amplitude == 20e3 and case.oscillator.force_amplitude == 30e3
    assert new.well == case.well and new.string == case.string
    other = case.replace(
        **{
            "oscillator.frequency": "20 Hz",
            "string.sections[0].od": "6.75 in",
            "well.total_depth": "5000 m",
        }
    )
    assert other.oscillator.frequency == 20
    assert other.string.sections[0].od == pytest.approx(6.75 * 0.0254)
    assert other.string.total_length == pytest.approx(5000)  # top pipe re-fitted
    with pytest.raises(CaseError, match="did you mean 'force_amplitude'"):
        case.replace({"oscillator.force_amplitud": 1.0})
    with pytest.raises(CaseError, match="dimension"):
        case.replace({"operation.wob": "3 m"})
    with pytest.raises(CaseError, match="out of range"):
        case.replace({"string.sections.5.od": 0.1})
    assert case.replace({"numerics.dt": 1e-5}).numerics.dt == 1e-5
    assert case.replace({}) == case


def test_errors_pickle_with_context():
    err = CaseError("bad", key="a.b", file="x.toml", line=3)
    back = pickle.loads(pickle.dumps(err))
    assert (back.key, back.file, back.line, str(back)) == ("a.b", "x.toml", 3, str(err))
    sim = pickle.loads(pickle.dumps(SimulationError("NaN", step=10, node=4)))
    assert (sim.step, sim.node) == (10, 4) and "node 4" in str(sim)
    assert isinstance(err, ValueError) and isinstance(sim, RuntimeError)


def test_numerics_time_step_cfl():
    num = Numerics(ds=0.6)
    assert num.time_step(5000.0) == pytest.approx(0.9 * 0.6 / 5000)
    assert Numerics(ds=0.6, dt=1e-4).time_step(5000.0) == 1e-4
    with pytest.raises(UnstableStepError):
        Numerics(ds=0.6, dt=2e-4).time_step(5000.0)
    assert num.total_time(16.0) == pytest.approx(5 + 10 / 16)


def test_string_lookup_from_hook_and_buoyancy():
    collars = Section(length=200, od=0.1651, id=0.06985, linear_mass=135.0, youngs_modulus=2e11)
    dp = Section(length=1000, od=0.127, id=0.1086, linear_mass=32.6, youngs_modulus=2e11)
    string = DrillString((collars, dp))
    nodes = string.at([0.0, 5000 - 200.0, 5000 - 199.0, 5000.0], fluid_density=1350, length=5000)
    assert nodes.section.tolist() == [1, 0, 0, 0]  # boundary node takes the lower section
    bf = 1 - 1350 / 7850
    assert nodes.q[0] == pytest.approx(9.80665 * 32.6 * bf)
    assert nodes.q[-1] == pytest.approx(9.80665 * 135.0 * bf)
    assert nodes.wave_speed[0] == pytest.approx(math.sqrt(dp.ea / 32.6))
    fitted = string.fitted(5000)
    assert [s.length for s in fitted.sections] == [200, 4800]
    assert [s.length for s in string.fitted(150).sections] == [150]
    plain = Section.from_density(length=1, od=0.1, id=0.05, density=7850, youngs_modulus=2e11)
    assert plain.linear_mass == pytest.approx(7850 * plain.area)


def test_fluid_couette_coefficient():
    fluid = Fluid(density=1350, viscosity=0.03)
    c = fluid.shear_coefficient_at([0.127, 0.1651], hole_diameter=0.2159)
    assert c == pytest.approx([0.03 / ((0.2159 - 0.127) / 2), 0.03 / ((0.2159 - 0.1651) / 2)])
    assert Fluid(density=1000, shear_coefficient=2.0).shear_coefficient_at([0.1], 0.2)[0] == 2.0
    with pytest.raises(ValueError):
        Fluid(density=1000)


def test_build_case_from_dict_and_node_grid():
    case = load_case(JHW_X)
    again = build_case(case.inputs)
    assert again.to_dict()["string"] == case.to_dict()["string"]
    wn, sn = case.node_grid()
    assert wn.s.size == sn.s.size and np.all(np.diff(wn.s) <= 0.6 + 1e-12)
    assert sn.section[0] == 1 and sn.section[-1] == 0


def test_per_fluid_tables_override_the_base_fluid(tmp_path):
    import tomllib

    from aotsim.case import build_case
    from aotsim.errors import CaseError

    src = Path(__file__).resolve().parents[2] / "datasets" / "wells" / "jhw-x.toml"
    raw = tomllib.loads(src.read_text())
    raw["fluids"] = {
        "WBM": {"viscosity": "15 cP"},
        "BRINE": {"shear_coefficient": 2.0, "density": "1.1 g/cm^3"},
    }
    case = build_case(raw, src)
    assert case.fluid_names == ("WBM", "BRINE")
    wbm = case.for_fluid("WBM").fluid
    assert wbm.viscosity == pytest.approx(0.015) and wbm.density == case.fluid.density
    brine = case.for_fluid("BRINE").fluid
    assert brine.shear_coefficient == 2.0 and brine.viscosity is None
    assert brine.density == pytest.approx(1100.0)
    assert case.for_fluid("OBM") is case  # no table: the base fluid
    raw["fluids"] = {"WBM": {"viscosty": 0.01}}
    with pytest.raises(CaseError, match=r"fluids\.WBM\.viscosty.*viscosity"):
        build_case(raw, src)


def test_steady_rule_keys_reach_the_solver():
    from aotsim.solver import SolverOptions, problem_from_case

    src = Path(__file__).resolve().parent / "data" / "short.toml"
    case = load_case(src, {"numerics.steady_tol": 0.05, "numerics.max_settle_time": "30 s"})
    assert case.numerics.steady_tol == 0.05 and case.numerics.max_settle_time == 30.0
    pb = problem_from_case(case)
    assert pb.steady_tol == 0.05 and pb.max_settle_time == 30.0
    pb = problem_from_case(case, options=SolverOptions(steady_tol=None))
    assert pb.steady_tol is None  # an explicit option wins over the case
    assert problem_from_case(load_case(src)).steady_tol == 0.01


def test_oscillator_excitation_reading_and_pump(tmp_path):
    """[oscillator] excitation / tool_mass / damping, and [pump] setting f and F_0."""
    import tomllib

    from aotsim.case.oscillator import pump_excitation
    from aotsim.solver import problem_from_case

    raw = tomllib.loads(UNITS)
    case = build_case(raw)
    assert case.oscillator.excitation == "pressure_pair" and case.pump is None  # the default
    raw["oscillator"] |= {"excitation": "study", "tool_mass": "1 t", "damping": "5 kN*s/m"}
    case = build_case(raw)
    assert case.oscillator.tool_mass == 1000.0 and case.oscillator.damping == 5000.0
    pb = problem_from_case(case, ds=6.0)
    assert pb.drive.excitation == "study" and pb.chain.tool_mass == (500.0, 500.0)
    assert pb.chain.tool_damping == 5000.0
    raw["oscillator"]["excitation"] = "both"
    with pytest.raises(CaseError, match=r"oscillator\.excitation.*pressure_pair"):
        build_case(raw)
    # the pump: f ∝ Q (power section), ΔP ∝ ρQ² (orifice), F_0 = ΔP·A
    raw = tomllib.loads(UNITS)
    rating = {
        "piston_area": "11.3 in^2",
        "rated_flow": "2000 L/min",
        "rated_frequency": "16 Hz",
        "rated_pressure_drop": "600 psi",
        "rated_density": "1.2 g/cm^3",
    }
    for k in ("force_amplitude", "frequency"):
        raw["oscillator"].pop(k)
    raw["oscillator"] |= rating
    raw["pump"] = {"flow_rate": "2500 L/min"}
    case = build_case(raw)
    area = 11.3 * 0.0254**2
    dp = 600 * 6894.757 * (1350 / 1200) * 1.25**2
    assert case.oscillator.frequency == pytest.approx(20.0)
    assert case.oscillator.force_amplitude == pytest.approx(dp * area, rel=1e-6)
    f, dp2, f0 = pump_excitation(
        2500 / 6e4, 1350.0, rated_flow=2000 / 6e4, rated_frequency=16.0,
        rated_pressure_drop=600 * 6894.757, piston_area=area, rated_density=1200.0,
    )  # fmt: skip
    assert (f, f0) == pytest.approx((20.0, case.oscillator.force_amplitude))
    # overrides go through the pump; the knobs are no longer independent
    lower = case.replace({"pump.flow_rate": "1000 L/min"})
    assert lower.oscillator.frequency == pytest.approx(8.0)
    with pytest.raises(CaseError, match=r"oscillator\.frequency.*pump"):
        case.replace({"oscillator.frequency": "10 Hz"})
    raw["oscillator"].pop("piston_area")
    with pytest.raises(CaseError, match=r"oscillator\.piston_area.*required"):
        build_case(raw)
    raw = tomllib.loads(UNITS)
    raw["oscillator"].pop("frequency")
    with pytest.raises(CaseError, match=r"oscillator\.frequency.*required"):
        build_case(raw)
