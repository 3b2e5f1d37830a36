"""Header cells: units in brackets or parentheses, vendor names, a dimensionless friction."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aotfit import synth
from aotfit.errors import LogFormatError
from aotfit.logs import format_log, parse_log_text
from aotfit.logs.header import _split_cell
from aotfit.logs.names import _canonical_name
from aotfit.logs.units import _resolve_unit

ROWS = "0,0,5,0.6\n0.1,100,5,0.6\n0.2,200,5,0.61\n0.3,100,5,-0.6\n0.4,0,5,-0.61\n"


def _log(header: str, rows: str = ROWS, **kw):
    return parse_log_text(header + "\n" + rows, "vendor.csv", **kw)


@pytest.mark.parametrize(
    "header",
    [
        "Time (s),Position (um),Normal (N),Friction (N)",
        "Time(s),Position(um),Normal(N),Friction(N)",
        "Time [s],Position [um],Normal [N],Friction [N]",
        '"Time (s)","Position (µm)","Fn (N)","Ff (N)"',
        "time (s),Displ(microns),Load (N),Friction (N)",
    ],
)
def test_units_in_parentheses_or_brackets(header: str) -> None:
    log = _log(header)
    assert log.t[1] == pytest.approx(0.1)
    assert log.x is not None and log.x[1] == pytest.approx(100e-6)
    assert log.normal is not None and log.normal[0] == pytest.approx(5.0)
    assert log.friction is not None and log.friction[0] == pytest.approx(0.6)


def test_microns_and_micro_newtons_are_units() -> None:
    assert _resolve_unit("microns", "[length]", "x") == (pytest.approx(1e-6), 0.0)
    assert _resolve_unit("micron", "[length]", "x")[0] == pytest.approx(1e-6)
    assert _resolve_unit("uN", "[mass] * [length] / [time] ** 2", "x")[0] == pytest.approx(1e-6)


def test_provenance_keeps_the_header_as_written() -> None:
    log = _log("Time (s),Displ(microns),Load (N),Friction (N)")
    assert dict(log.provenance["columns"]) == {
        "time": "Time (s)",
        "displacement": "Displ(microns)",
        "normal_force": "Load (N)",
        "friction_force": "Friction (N)",
    }
    assert log.units["displacement"] == "microns"


@pytest.mark.parametrize(
    ("alias", "canonical"),
    [
        ("Displ", "displacement"),
        ("Position", "position"),
        ("Pos", "position"),
        ("Load", "normal_force"),
        ("Normal Load", "normal_force"),
        ("COF", "friction_coefficient"),
        ("Coefficient of Friction", "friction_coefficient"),
        ("Ff", "friction_force"),
        ("Fn", "normal_force"),
        ("Friction", "friction_force"),
        ("Fx", "fx"),  # the axis letters need a profile or --column
        ("Fz", "fz"),
    ],
)
def test_known_vendor_names(alias: str, canonical: str) -> None:
    assert _canonical_name(alias) == canonical


@pytest.mark.parametrize("header", ["Friction []", "Friction [-]", "Friction ()", "COF", "mu"])
def test_a_dimensionless_friction_column_is_the_coefficient(header: str) -> None:
    log = _log(f"Time (s),Position (um),Normal (N),{header}")
    assert "friction_coefficient" in log.columns and "friction_force" not in log.columns
    assert log.mu[0] == pytest.approx(0.6)


def test_friction_in_percent_is_the_coefficient() -> None:
    rows = ROWS.replace(",0.6", ",60").replace(",-0.6", ",-60").replace("0.61", "61")
    log = _log("Time (s),Position (um),Normal (N),Friction (%)", rows)
    assert log.mu[0] == pytest.approx(0.6)


def test_unitless_friction_below_two_is_the_coefficient() -> None:
    log = _log("Time (s),Position (um),Normal (N),Friction")
    assert log.units["friction_coefficient"] == "-"
    assert np.max(np.abs(log.mu)) == pytest.approx(0.61)


def test_unitless_friction_of_large_values_is_refused() -> None:
    rows = ROWS.replace(",0.6", ",6.0").replace(",-0.6", ",-6.0").replace("0.61", "6.1")
    with pytest.raises(LogFormatError) as info:
        _log("Time (s),Position (um),Normal (N),Friction", rows)
    msg = str(info.value)
    assert msg.startswith("vendor.csv:1: column 'friction_force' ('Friction'): expected a unit")
    assert "too large for a friction coefficient" in msg


def test_unbalanced_parenthesis_is_refused() -> None:
    with pytest.raises(LogFormatError, match="unbalanced"):
        _log("Time (s),Position (um),Normal N),Friction (N)")


def test_unknown_unit_in_parentheses_names_it() -> None:
    with pytest.raises(LogFormatError, match="unknown unit 'furlongz'"):
        _log("Time (s),Position (furlongz),Normal (N),Friction (N)")


_NAMES = st.text(
    alphabet=st.characters(whitelist_categories=("Lu", "Ll", "Nd"), whitelist_characters="_ -."),
    min_size=1,
    max_size=12,
).filter(lambda s: s.strip() == s and s[-1] not in "-.")
_UNITS = st.sampled_from(["s", "ms", "mm", "um", "microns", "N", "uN", "mm/s", "1/(min)", "%", "-"])


@settings(deadline=None)  # the property is about names, not time (a loaded machine is slow)
@given(name=_NAMES, unit=_UNITS, style=st.sampled_from(["[{}]", " [{}]", " ({})", "({})"]))
def test_split_cell_round_trip(name: str, unit: str, style: str) -> None:
    """Brackets and parentheses, with or without a space, give the same name and unit."""
    got_name, got_unit, explicit = _split_cell(name + style.format(unit), "h")
    assert (got_name, got_unit, explicit) == (name, unit, True)


@settings(deadline=None)  # pint's first unit lookup takes seconds; timing is not the property
@given(unit=st.sampled_from(["s", "ms", "mm", "um", "microns", "in", "N", "kN", "lbf", "mm/s"]))
def test_brackets_and_parentheses_convert_alike(unit: str) -> None:
    dims = {"s": "[time]", "ms": "[time]", "N": "[mass] * [length] / [time] ** 2"}
    dims |= {"kN": dims["N"], "lbf": dims["N"], "mm/s": "[length] / [time]"}
    expected = dims.get(unit, "[length]")
    a = _split_cell(f"x [{unit}]", "h")[1]
    b = _split_cell(f"x({unit})", "h")[1]
    assert _resolve_unit(a, expected, "h") == _resolve_unit(b, expected, "h")


def test_unused_column_in_an_unknown_unit_is_kept_as_written() -> None:
    log = _log("Time (s),Position (um),Normal (N),Friction (N),Channel 3 (raw)", _extra(ROWS))
    assert log.units["channel_3"] == "raw"
    assert log.columns["channel_3"][0] == 7.0


def _extra(rows: str) -> str:
    return "".join(f"{row},7\n" for row in rows.strip().split("\n"))


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 1000), style=st.sampled_from([" ({})", "({})"]))
def test_a_log_with_parenthesised_units_reads_as_with_brackets(seed: int, style: str) -> None:
    log = synth.shaker("coulomb", {"mu_c": 0.3}, duration=0.2, seed=seed)
    text = format_log(log)
    lines = text.split("\n")
    index = next(i for i, line in enumerate(lines) if line and not line.startswith("#"))
    cells = []
    for cell in lines[index].split(","):
        name, _, unit = cell.partition(" [")
        cells.append(name + style.format(unit.rstrip("]")))
    lines[index] = ",".join(cells)
    brackets, parentheses = parse_log_text(text), parse_log_text("\n".join(lines))
    for name, values in brackets.columns.items():
        np.testing.assert_array_equal(parentheses.columns[name], values)
