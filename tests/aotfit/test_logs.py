"""Tests of the lab-log reader aotfit.logs."""

from __future__ import annotations

import hashlib
import pickle
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from aotfit.errors import LogFormatError
from aotfit.logs import (
    CANONICAL_COLUMNS,
    Log,
    derive_velocity,
    format_log,
    parse_log_text,
    read_log,
    read_logs,
)

HEADER = "time [s],position [mm],velocity [mm/s],normal_force [N],friction_force [N],stage [-]"
META = """# kind: tribometer
# steel: G105
# fluid: OBM
# rock: shale
# replicate: 1
# normal_load [N]: 40
"""
ROWS = """0,0.00025,0.1,39.94,12.057,1
0.1,0.01025,0.1,39.95,12.101,1
0.2,0.02025,0.1,39.96,12.088,1
0.3,0.01025,-0.1,39.97,-12.070,2
0.4,0.00025,-0.1,39.98,-12.093,2
"""
VALID = META + HEADER + "\n" + ROWS  # header on line 7, rows on lines 8..12

SHAKER = """# kind: shaker
# normal_load [N]: 100
# frequency [Hz]: 50
# amplitude [mm]: 0.5
time [s],displacement [mm],friction_force [N]
0,0,1
0.001,0.1,2
0.002,0.2,3
0.003,0.1,-2
0.004,0.0,-3
"""

CURVE = """# kind: curve
velocity [mm/s],friction_coefficient [-],friction_coefficient_std [-],n [-]
-1,-0.31,0.01,5
0.1,0.25,0.02,5
1,0.28,0.01,6
"""


def write(tmp_path: Path, text: str, name: str = "run.csv") -> Path:
    path = tmp_path / name
    path.write_bytes(text.encode("utf-8"))
    return path


def error_of(text: str, path: str = "lab/run7.csv", **kwargs: object) -> str:
    with pytest.raises(LogFormatError) as info:
        parse_log_text(text, path, **kwargs)
    return str(info.value)


# --------------------------------------------------------------------------- happy path


def test_reads_valid_log_into_si(tmp_path: Path) -> None:
    path = write(tmp_path, VALID)
    log = read_log(path)
    assert log.kind == "tribometer"
    assert log.path == str(path)
    assert log.n_rows == 5
    np.testing.assert_allclose(log.t, [0, 0.1, 0.2, 0.3, 0.4])
    np.testing.assert_allclose(log.x[:2], [0.25e-6, 10.25e-6])
    np.testing.assert_allclose(log.v, [1e-4, 1e-4, 1e-4, -1e-4, -1e-4])
    np.testing.assert_allclose(log.friction[3], -12.070)
    # mu from the file's own cells (friction_force / normal_force of each row), not from
    # the log's friction and normal properties, which mu is computed from
    cells = [[float(c) for c in row.split(",")] for row in ROWS.strip().splitlines()]
    np.testing.assert_allclose(log.mu, [r[4] / r[3] for r in cells], rtol=1e-12)
    np.testing.assert_allclose(log.mu[0], 12.057 / 39.94, rtol=1e-12)
    np.testing.assert_array_equal(log.stage, [1, 1, 1, 2, 2])
    assert log.meta["normal_load"] == 40.0
    assert log.replicate == 1 and isinstance(log.meta["replicate"], int)
    assert log.combo == "G105/OBM/shale"
    assert log.units == {
        "time": "s",
        "position": "mm",
        "velocity": "mm/s",
        "normal_force": "N",
        "friction_force": "N",
        "stage": "-",
    }
    assert log.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()
    described = log.describe()
    assert described.pop("warnings") == []
    assert described.pop("provenance")["sign"]["flipped"] is False
    assert described == {
        "path": str(path),
        "sha256": log.sha256,
        "kind": "tribometer",
        "steel": "G105",
        "fluid": "OBM",
        "rock": "shale",
        "replicate": 1,
        "n_rows": 5,
    }
    assert not log.velocity_derived and log.dropped_rows == 0


def test_log_is_read_only_and_picklable() -> None:
    log = parse_log_text(VALID)
    with pytest.raises(ValueError):
        log.columns["time"][0] = 5.0
    with pytest.raises(TypeError):
        log.columns["time"] = np.zeros(5)  # type: ignore[index]
    clone = pickle.loads(pickle.dumps(log))
    np.testing.assert_array_equal(clone.v, log.v)
    assert clone.meta == log.meta


def test_normal_from_metadata_when_no_column() -> None:
    text = VALID.replace(",normal_force [N]", "").replace(",39.9", ",@")
    text = "\n".join(
        ",".join(c for c in line.split(",") if not c.startswith("@")) for line in text.split("\n")
    )
    log = parse_log_text(text)
    assert "normal_force" not in log.columns
    np.testing.assert_array_equal(log.normal, np.full(5, 40.0))
    np.testing.assert_allclose(log.mu[0], 12.057 / 40.0)


def test_read_logs_reads_each(tmp_path: Path) -> None:
    logs = read_logs([write(tmp_path, VALID, "a.csv"), write(tmp_path, SHAKER, "b.csv")])
    assert [log.kind for log in logs] == ["tribometer", "shaker"]
    assert read_logs(write(tmp_path, CURVE, "c.csv"))[0].kind == "curve"


def test_curve_log_has_index_time() -> None:
    log = parse_log_text(CURVE)
    np.testing.assert_array_equal(log.t, [0.0, 1.0, 2.0])
    np.testing.assert_allclose(log.v, [-1e-3, 1e-4, 1e-3])
    np.testing.assert_allclose(log.mu, [-0.31, 0.25, 0.28])
    assert log.friction is None and log.x is None and log.normal is None


def test_canonical_columns_table() -> None:
    assert CANONICAL_COLUMNS["time"] == "[time]"
    assert CANONICAL_COLUMNS["friction_coefficient"] == ""
    assert CANONICAL_COLUMNS["velocity"] == "[length] / [time]"


# --------------------------------------------------------------------------- bad input


def test_empty_file(tmp_path: Path) -> None:
    path = write(tmp_path, "", "empty.csv")
    with pytest.raises(LogFormatError, match=r"empty\.csv: empty file"):
        read_log(path)
    assert "empty file" in error_of("\n  \n\r\n")


def test_no_header_when_first_line_is_data() -> None:
    msg = error_of("0,1,2\n1,2,3\n2,3,4\n")
    assert msg.startswith("lab/run7.csv:1: no header line")


def test_no_header_after_metadata() -> None:
    msg = error_of(META)
    assert "lab/run7.csv:" in msg and "no header line" in msg


def test_missing_required_column_lists_present_columns() -> None:
    text = META + "time [s],position [mm],normal_force [N]\n0,0,1\n1,1,1\n2,2,1\n"
    msg = error_of(text)
    assert msg.startswith("lab/run7.csv:7: tribometer log is missing required column")
    assert "'friction_force' or 'friction_coefficient'" in msg
    assert "columns present: time, position, normal_force" in msg


def test_no_normal_force_is_read_and_recorded() -> None:
    """Issue 8: a log without a normal force is valid; its provenance says so."""
    text = VALID.replace("# normal_load [N]: 40\n", "").replace(",normal_force [N]", "")
    text = "\n".join(
        ",".join(c for c in line.split(",") if not c.startswith("39.9"))
        for line in text.split("\n")
    )
    log = parse_log_text(text)
    assert log.normal is None
    assert log.provenance["normal_force"] == {"source": "none", "value_N": None}


def test_non_numeric_cell_names_line_and_column() -> None:
    text = VALID.replace("12.101", "abc")
    assert error_of(text) == (
        "lab/run7.csv:9: column 'friction_force': expected a number, got 'abc'"
    )


def test_wrong_number_of_cells() -> None:
    text = VALID.replace("0.2,0.02025,0.1,39.96,12.088,1", "0.2,0.02025,0.1,39.96,12.088")
    msg = error_of(text)
    assert msg.startswith("lab/run7.csv:10: expected 6 cells separated by ','")
    assert "got 5" in msg


@pytest.mark.parametrize("token", ["nan", "NaN", "", "NA"])
def test_nan_rows_refused_or_dropped(token: str) -> None:
    text = VALID.replace("39.95", token)
    msg = error_of(text)
    assert msg.startswith("lab/run7.csv:9: column 'normal_force': expected a number, got missing")
    assert "drop_nan=True" in msg
    log = parse_log_text(text, drop_nan=True)
    assert log.dropped_rows == 1 and log.n_rows == 4
    np.testing.assert_allclose(log.t, [0, 0.2, 0.3, 0.4])


def test_dropping_nan_rows_still_names_the_right_line() -> None:
    text = VALID.replace("39.95", "nan").replace("0.3,0.01025", "0.1,0.01025")
    assert error_of(text, drop_nan=True).startswith("lab/run7.csv:11: column 'time'")


def test_time_not_strictly_increasing_names_line() -> None:
    text = VALID.replace("0.3,0.01025", "0.2,0.01025")
    msg = error_of(text)
    assert msg.startswith("lab/run7.csv:11: column 'time': expected strictly increasing time")
    assert "got 0.2 s after 0.2 s" in msg


def test_unknown_unit() -> None:
    msg = error_of(VALID.replace("position [mm]", "position [furlongz]"))
    assert msg == "lab/run7.csv:7: column 'position': unknown unit 'furlongz'"


def test_unit_of_wrong_dimension() -> None:
    msg = error_of(VALID.replace("friction_force [N]", "friction_force [kg]"))
    assert msg.startswith("lab/run7.csv:7: column 'friction_force': expected a unit of force")
    assert "got [kg] of [mass]" in msg


def test_dimensional_column_without_unit() -> None:
    msg = error_of(VALID.replace("time [s]", "time"))
    assert msg.startswith("lab/run7.csv:7: column 'time': expected a unit of time")
    assert "got no unit" in msg


def test_unknown_kind_in_file_and_argument() -> None:
    msg = error_of(VALID.replace("kind: tribometer", "kind: pendulum"))
    assert msg.startswith("lab/run7.csv:1: metadata 'kind': unknown kind 'pendulum'")
    assert "tribometer, shaker, curve" in msg
    assert "unknown kind 'rig'" in error_of(VALID, kind="rig")


def test_conflicting_kind_curve_with_time_series() -> None:
    msg = error_of(SHAKER.replace("kind: shaker", "kind: curve"))
    assert msg.startswith("lab/run7.csv:5: conflicting kind: kind is 'curve'")
    assert "shaker" in msg


def test_conflicting_kind_shaker_without_displacement() -> None:
    msg = error_of(VALID.replace("kind: tribometer", "kind: shaker"))
    assert "conflicting kind" in msg and "'shaker'" in msg


def test_conflicting_kind_between_file_and_caller() -> None:
    msg = error_of(VALID, kind="curve")
    assert msg.startswith("lab/run7.csv:1: conflicting kind")
    assert parse_log_text(VALID, kind="tribometer").kind == "tribometer"


def test_cannot_infer_kind() -> None:
    msg = error_of("a [-],b [-]\n1,2\n3,4\n5,6\n")
    assert msg.startswith("lab/run7.csv:1: cannot infer the kind from columns (a, b)")


def test_duplicate_column_via_alias() -> None:
    text = CURVE.replace("friction_coefficient_std [-]", "MU [-]")
    msg = error_of(text)
    assert msg.startswith("lab/run7.csv:2: column 3 'MU [-]' duplicates column 2")
    assert "friction_coefficient" in msg


@pytest.mark.parametrize("line", ["# steel G105", "# : 5", "# normal_load [N: 40"])
def test_malformed_metadata_line(line: str) -> None:
    msg = error_of(VALID.replace("# steel: G105", line))
    assert msg.startswith("lab/run7.csv:2: ")
    assert "malformed metadata line" in msg or "expected 'name [unit]'" in msg


def test_duplicate_metadata_key() -> None:
    msg = error_of(VALID.replace("# rock: shale", "# Steel: X95"))
    assert msg == "lab/run7.csv:4: metadata 'steel' repeats line 2"


@pytest.mark.parametrize(
    "key,unit",
    [("normal_load", "N"), ("frequency", "Hz"), ("amplitude", "mm"), ("drive_velocity", "mm/s")],
)
def test_non_numeric_quantity_metadata(key: str, unit: str) -> None:
    text = VALID.replace("# normal_load [N]: 40", f"# {key} [{unit}]: forty")
    msg = error_of(text)
    assert msg == f"lab/run7.csv:6: metadata '{key}': expected a number in [{unit}], got 'forty'"


def test_quantity_metadata_needs_unit() -> None:
    msg = error_of(VALID.replace("# normal_load [N]: 40", "# normal_load: 40"))
    assert msg.startswith("lab/run7.csv:6: metadata 'normal_load': expected a unit in brackets")


def test_fewer_than_three_rows() -> None:
    text = META + HEADER + "\n" + "\n".join(ROWS.splitlines()[:2]) + "\n"
    assert error_of(text) == "lab/run7.csv: expected at least 3 data rows, got 2"


def test_infinite_cell_refused() -> None:
    msg = error_of(VALID.replace("39.97", "inf"))
    assert msg == "lab/run7.csv:11: column 'normal_force': expected a finite number, got 'inf'"


def test_comment_line_inside_data() -> None:
    text = VALID.replace("0.3,0.01025", "# pause\n0.3,0.01025")
    assert error_of(text).startswith("lab/run7.csv:11: expected a data row, got a '#' line")


def test_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "latin.csv"
    path.write_bytes(VALID.replace("G105", "G105\xb0").encode("latin-1"))
    with pytest.raises(LogFormatError, match=r"latin\.csv: expected UTF-8 text"):
        read_log(path)


# --------------------------------------------------------------------------- units


def test_imperial_and_milli_units_converted_to_si() -> None:
    text = """# kind: shaker
# normal_load [lbf]: 9
# amplitude [in]: 0.01
# drive_velocity [um/s]: 250
time [ms],displacement [in],velocity [um/s],friction_force [kip],normal_force [lbf]
0,0,0,0.001,9
1,0.001,-25.4,-0.002,9
2,0.002,25.4,0.003,9
"""
    log = parse_log_text(text)
    np.testing.assert_allclose(log.t, [0, 1e-3, 2e-3])
    np.testing.assert_allclose(log.x, [0, 25.4e-6, 50.8e-6])
    np.testing.assert_allclose(log.v, [0, -25.4e-6, 25.4e-6])
    np.testing.assert_allclose(log.friction, [4.4482216152605, -8.896443230521, 13.344664845782])
    np.testing.assert_allclose(log.normal, 9 * 4.4482216152605)
    assert log.meta["normal_load"] == pytest.approx(40.0339945373)
    assert log.meta["amplitude"] == pytest.approx(254e-6)
    assert log.meta["drive_velocity"] == pytest.approx(250e-6)
    assert log.units["friction_force"] == "kip"


def test_percent_coefficient_and_extra_columns() -> None:
    text = """velocity [m/s],mu [%],temperature [degC],operator note [-],rpm
-0.01,-30,25,1,7
0.01,30,26,2,8
0.02,31,27,3,9
"""
    log = parse_log_text(text)
    assert log.kind == "curve"
    np.testing.assert_allclose(log.mu, [-0.30, 0.30, 0.31])
    np.testing.assert_allclose(log.columns["temperature"], [298.15, 299.15, 300.15])
    np.testing.assert_array_equal(log.columns["operator_note"], [1, 2, 3])
    np.testing.assert_array_equal(log.columns["rpm"], [7, 8, 9])
    assert log.units["temperature"] == "degC" and log.units["rpm"] == "-"


def test_frequency_metadata_in_rpm_like_units() -> None:
    log = parse_log_text(SHAKER.replace("# frequency [Hz]: 50", "# frequency [1/min]: 600"))
    assert log.meta["frequency"] == pytest.approx(10.0)


def test_unknown_metadata_keys_kept() -> None:
    text = "# Operator: J. Doe\n# Temperature [degC]: 20\n# sample id: 007\n" + VALID
    log = parse_log_text(text)
    assert log.meta["operator"] == "J. Doe"
    assert log.meta["temperature"] == pytest.approx(293.15)
    assert log.meta["sample_id"] == "007"


# --------------------------------------------------------------------------- text layout


@pytest.mark.parametrize("delimiter", [",", ";", "\t"])
def test_delimiters_sniffed(delimiter: str) -> None:
    text = META + (HEADER + "\n" + ROWS).replace(",", delimiter)
    log = parse_log_text(text)
    np.testing.assert_allclose(log.friction, [12.057, 12.101, 12.088, -12.070, -12.093])


def test_bom_crlf_trailing_blanks_and_whitespace(tmp_path: Path) -> None:
    text = VALID.replace(",", " ,  ").replace("\n", "\r\n") + "\r\n  \r\n\r\n"
    path = tmp_path / "bom.csv"
    raw = b"\xef\xbb\xbf" + text.encode("utf-8")
    path.write_bytes(raw)
    log = read_log(path)
    np.testing.assert_allclose(log.friction[1], 12.101)
    assert log.n_rows == 5 and log.steel == "G105"
    assert log.sha256 == hashlib.sha256(raw).hexdigest()


def test_case_insensitive_names_and_aliases() -> None:
    text = """# KIND: Tribometer
# Normal Load [N]: 40
# STEEL:  S135
T [s],X [mm],FF [N],Fn [N]
0,0,1,40
1,1,2,40
2,0,-1,40
3,-1,-2,40
"""
    log = parse_log_text(text)
    assert log.kind == "tribometer" and log.steel == "S135"
    assert set(log.columns) == {"time", "position", "friction_force", "normal_force", "velocity"}
    assert log.velocity_derived
    spelled_out = parse_log_text(text.replace("FF [N]", " Friction Force [N] "))
    np.testing.assert_array_equal(spelled_out.friction, [1, 2, -1, -2])


def test_double_hash_lines_are_comments() -> None:
    log = parse_log_text("## exported by rig 3\n" + VALID)
    assert log.n_rows == 5


# --------------------------------------------------------------------------- kinds


def test_infer_shaker_from_displacement() -> None:
    log = parse_log_text(SHAKER.replace("# kind: shaker\n", ""))
    assert log.kind == "shaker" and log.velocity_derived
    assert log.meta["frequency"] == 50.0 and log.meta["amplitude"] == pytest.approx(5e-4)


@pytest.mark.parametrize(
    "alias,canonical",
    [
        ("mu", "friction_coefficient"),
        ("COF", "friction_coefficient"),
        ("disp", "displacement"),
        ("slip", "displacement"),
        ("x", "position"),
        ("t", "time"),
        ("v", "velocity"),
        ("Fn", "normal_force"),
        ("normal", "normal_force"),
        ("ff", "friction_force"),
        ("Friction", "friction_force"),
        ("Normal-Force", "normal_force"),
    ],
)
def test_alias_table(alias: str, canonical: str) -> None:
    from aotfit.logs import _canonical_name

    assert _canonical_name(f" {alias} ") == canonical


def test_infer_tribometer_and_curve() -> None:
    assert parse_log_text(VALID.replace("# kind: tribometer\n", "")).kind == "tribometer"
    assert parse_log_text(CURVE.replace("# kind: curve\n", "")).kind == "curve"


# --------------------------------------------------------------------------- sign rule


UNSIGNED = META + HEADER + "\n" + ROWS.replace("-12.", "12.")


def test_unsigned_force_refused() -> None:
    msg = error_of(UNSIGNED)
    assert msg.startswith("lab/run7.csv: column 'friction_force': expected a force signed like")
    assert "never changes sign while the velocity does" in msg
    assert "--unsigned-force" in msg


def test_unsigned_force_takes_sign_from_velocity() -> None:
    log = parse_log_text(UNSIGNED, unsigned_force=True)
    np.testing.assert_allclose(log.friction, [12.057, 12.101, 12.088, -12.070, -12.093])


def test_unsigned_coefficient_refused_and_fixed() -> None:
    text = CURVE.replace("-0.31", "0.31")
    assert "column 'friction_coefficient'" in error_of(text)
    np.testing.assert_allclose(parse_log_text(text, unsigned_force=True).mu, [-0.31, 0.25, 0.28])


def test_noisy_magnitude_with_small_negative_dips_refused(rng: np.random.Generator) -> None:
    t = np.linspace(0.0, 2.0, 400)
    v = 1e-3 * np.cos(2 * np.pi * t)
    force = 12.0 * np.abs(v) / 1e-3 + rng.normal(0, 0.3, t.size)
    assert force.min() < 0  # the magnitude dips below zero near reversals
    columns = {"time": t, "velocity": v, "friction_force": force, "normal_force": np.full(400, 40)}
    with pytest.raises(LogFormatError, match="unsigned_force=True"):
        Log.from_arrays("tribometer", columns)
    fixed = Log.from_arrays("tribometer", columns, unsigned_force=True)
    np.testing.assert_allclose(fixed.friction, np.abs(force) * np.sign(v))


def test_unidirectional_positive_force_accepted() -> None:
    text = (
        VALID.replace("-0.1", "0.1")
        .replace("-12.", "12.")
        .replace("0.3,0.01025", "0.3,0.03025")
        .replace("0.4,0.00025", "0.4,0.04025")
    )
    assert np.all(parse_log_text(text).friction > 0)


# --------------------------------------------------------------------------- velocity


def _sine(n: int, cycles: float, rng: np.random.Generator | None = None, jitter: float = 0.0):
    t = np.linspace(0.0, cycles, n)
    if jitter:
        t = t + rng.uniform(-jitter, jitter, n) * (t[1] - t[0])
    amp, omega = 2e-3, 2 * np.pi
    return t, amp * np.sin(omega * t), amp * omega * np.cos(omega * t)


@pytest.mark.parametrize("n", [200, 2000, 20000])
def test_derived_velocity_of_sinusoid_within_one_percent(n: int) -> None:
    t, x, v = _sine(n, 3.0)
    est = derive_velocity(t, x)
    interior = slice(n // 20, -n // 20)
    assert np.max(np.abs(est[interior] - v[interior])) < 0.01 * np.max(np.abs(v))


def test_derived_velocity_with_noise(rng: np.random.Generator) -> None:
    t, x, v = _sine(3000, 3.0)
    est = derive_velocity(t, x + rng.normal(0, 1e-4 * 2e-3, x.size))
    interior = slice(150, -150)
    assert np.max(np.abs(est[interior] - v[interior])) < 0.01 * np.max(np.abs(v))


def test_derived_velocity_on_jittered_grid(rng: np.random.Generator) -> None:
    t, _, _ = _sine(2000, 3.0, rng, jitter=0.2)
    x, v = 2e-3 * np.sin(2 * np.pi * t), 2e-3 * 2 * np.pi * np.cos(2 * np.pi * t)
    est = derive_velocity(t, x)
    assert np.max(np.abs(est[100:-100] - v[100:-100])) < 0.01 * np.max(np.abs(v))


def test_derived_velocity_of_ramp_is_exact() -> None:
    t = np.arange(50) * 0.01
    np.testing.assert_allclose(derive_velocity(t, 3e-3 * t + 1.0), 3e-3, rtol=1e-9)


def test_window_rule_is_five_percent_of_shortest_stroke() -> None:
    from aotfit.logs import _shortest_stroke, _window

    t = np.arange(6000) / 1000.0  # 1 Hz at 1 kHz: strokes of 500 samples
    x = np.sin(2 * np.pi * t)
    assert abs(_shortest_stroke(x) - 500) <= 10
    assert _window(x) == 25
    assert _window(np.sin(2 * np.pi * np.arange(600) / 100.0)) == 5  # floor of 5 samples
    # a one-direction test has no strokes: the noise rule alone, here noise-free: the floor
    assert _window(np.arange(47_000.0)) == 5


def test_log_marks_derived_velocity() -> None:
    t, x, v = _sine(2000, 3.0)
    log = Log.from_arrays(
        "shaker",
        {"time": t, "displacement": x, "friction_force": np.sign(v)},
        {"normal_load": 10.0},
    )
    assert log.velocity_derived and log.units["velocity"] == "m/s"
    assert np.max(np.abs(log.v[100:-100] - v[100:-100])) < 0.01 * np.max(np.abs(v))
    text = format_log(log, columns={k: c for k, c in log.columns.items() if k != "velocity"})
    assert parse_log_text(text).velocity_derived


# --------------------------------------------------------------------------- from_arrays


def test_from_arrays_validates() -> None:
    t = np.arange(4.0)
    with pytest.raises(LogFormatError, match="<memory>: tribometer log is missing"):
        Log.from_arrays("tribometer", {"time": t, "velocity": t})
    with pytest.raises(LogFormatError, match="one length"):
        Log.from_arrays("curve", {"velocity": t, "mu": t[:3]})
    with pytest.raises(LogFormatError, match="never changes sign"):
        Log.from_arrays("curve", {"velocity": t - 1.5, "mu": np.full(4, 0.3)})
    with pytest.raises(LogFormatError, match=r"<memory>: row 2: column 'time'"):
        Log.from_arrays("tribometer", {"time": [0, 1, 1, 2], "velocity": t, "mu": t})
    log = Log.from_arrays("curve", {"velocity": t, "mu": t + 1}, {"steel": " G105 "})
    assert len(log.sha256) == 64 and log.steel == "G105" and log.units["velocity"] == "m/s"


# --------------------------------------------------------------------------- format_log


def test_format_log_round_trip_with_units() -> None:
    log = parse_log_text(VALID)
    for units, delimiter in [
        (None, ","),
        ({"position": "in", "friction_force": "lbf", "time": "ms"}, ";"),
    ]:
        text = format_log(log, units=units, delimiter=delimiter)
        back = parse_log_text(text)
        assert back.meta == log.meta and back.kind == log.kind
        for name, values in log.columns.items():
            np.testing.assert_allclose(back.columns[name], values, rtol=1e-9, atol=0)
    assert "position [in]" in text and "friction_force [lbf]" in text


def test_format_log_refuses_wrong_display_unit() -> None:
    with pytest.raises(ValueError, match="position"):
        format_log(parse_log_text(VALID), units={"position": "s"})


finite = st.floats(min_value=1e-6, max_value=1e3, allow_nan=False)


@st.composite
def tribometer_arrays(draw: st.DrawFn) -> dict[str, np.ndarray]:
    n = draw(st.integers(3, 30))
    steps = draw(st.lists(st.floats(1e-3, 10.0), min_size=n, max_size=n))
    speed = draw(st.lists(finite, min_size=n, max_size=n))
    sign = draw(st.lists(st.sampled_from([-1.0, 1.0]), min_size=n, max_size=n))
    force = draw(st.lists(finite, min_size=n, max_size=n))
    normal = draw(st.lists(finite, min_size=n, max_size=n))
    v = np.array(speed) * np.array(sign) * 1e-3
    return {
        "time": np.cumsum(steps),
        "velocity": v,
        "normal_force": np.array(normal),
        "friction_force": np.array(force) * np.sign(v),
    }


@settings(max_examples=100, deadline=None)
@given(tribometer_arrays(), st.sampled_from([",", ";", "\t"]))
def test_format_log_round_trip_property(columns: dict[str, np.ndarray], delimiter: str) -> None:
    log = Log.from_arrays("tribometer", columns, {"steel": "G105", "normal_load": 12.5})
    back = parse_log_text(format_log(log, delimiter=delimiter))
    assert back.meta["normal_load"] == 12.5
    for name, values in log.columns.items():
        np.testing.assert_allclose(back.columns[name], values, rtol=1e-9, atol=0)


# --------------------------------------------------------------------------- robustness

_NASTY = list(",;\t\n\r#[]:-.eE0123456789 \ufeff\x00") + ["nan", "inf", "[", "kip", "µ"]


@st.composite
def mutated_logs(draw: st.DrawFn) -> str:
    text = draw(st.sampled_from([VALID, SHAKER, CURVE, UNSIGNED]))
    operations = draw(
        st.lists(
            st.tuples(
                st.sampled_from(["delete_line", "delete_char", "insert", "duplicate_line"]),
                st.integers(0, 10_000),
                st.one_of(st.sampled_from(_NASTY), st.characters()),
            ),
            min_size=1,
            max_size=8,
        )
    )
    for op, position, char in operations:
        lines = text.split("\n")
        if op == "delete_line":
            del lines[position % len(lines)]
            text = "\n".join(lines)
        elif op == "duplicate_line":
            index = position % len(lines)
            lines.insert(index, lines[index])
            text = "\n".join(lines)
        elif op == "delete_char" and text:
            index = position % len(text)
            text = text[:index] + text[index + 1 :]
        else:
            index = position % (len(text) + 1)
            text = text[:index] + char + text[index:]
    return text


def _parses_or_log_format_error(text: str, **kwargs: bool) -> None:
    try:
        log = parse_log_text(text, "fuzz.csv", **kwargs)
    except LogFormatError as exc:
        assert str(exc).startswith("fuzz.csv")
        return
    assert log.n_rows >= 3
    assert all(np.all(np.isfinite(c)) for c in log.columns.values())


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated_logs(), st.booleans(), st.booleans())
def test_mutated_logs_parse_or_raise_log_format_error(
    text: str, unsigned: bool, drop: bool
) -> None:
    _parses_or_log_format_error(text, unsigned_force=unsigned, drop_nan=drop)


@settings(max_examples=200, deadline=None)
@given(st.text())
def test_arbitrary_text_parses_or_raises_log_format_error(text: str) -> None:
    _parses_or_log_format_error(text)


@settings(max_examples=50, deadline=None)
@given(st.binary())
def test_arbitrary_bytes_read_or_raise_log_format_error(
    tmp_path_factory: pytest.TempPathFactory, raw: bytes
) -> None:
    path = tmp_path_factory.mktemp("fuzz") / "fuzz.csv"
    path.write_bytes(raw)
    try:
        read_log(path)
    except LogFormatError as exc:
        assert str(path) in str(exc)


# --------------------------------------------------------------------------- speed


def test_reads_47000_rows_fast(tmp_path: Path, rng: np.random.Generator) -> None:
    n = 47_000
    t = np.arange(n) * 1e-3
    v = 1e-3 * np.cos(2 * np.pi * t)
    log = Log.from_arrays(
        "tribometer",
        {
            "time": t,
            "position": 1e-3 / (2 * np.pi) * np.sin(2 * np.pi * t),
            "velocity": v,
            "normal_force": 40 + rng.normal(0, 0.1, n),
            "friction_force": 12 * np.sign(v),
            "stage": np.repeat(np.arange(47.0), 1000),
        },
    )
    path = write(tmp_path, format_log(log), "big.csv")
    read_log(write(tmp_path, VALID, "warm.csv"))  # the unit registry is built once, lazily
    start = time.perf_counter()
    big = read_log(path)
    elapsed = time.perf_counter() - start
    assert big.n_rows == n
    np.testing.assert_allclose(big.v, v, rtol=1e-9)
    # a liveness bound, not a benchmark (the machine may be loaded): a reader gone
    # quadratic in the rows would take minutes here; scripts/bench_read.py times it
    assert elapsed < 10.0, f"read took {elapsed:.3f} s"
