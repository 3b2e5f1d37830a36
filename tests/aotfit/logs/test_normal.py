"""Logs without a normal force are valid; a known constant comes from the option or the profile."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from aotfit import synth
from aotfit.data import prepare
from aotfit.errors import LogFormatError
from aotfit.logs import ReadOptions, parse_log_text

TEXT = "time [s],displacement [mm],friction_force [N]\n" + "".join(
    f"{t:.3f},{np.sin(2 * np.pi * t):.6f},{2.0 * np.sign(np.cos(2 * np.pi * t)):.3f}\n"
    for t in np.arange(0, 2, 0.01)
)


def test_force_and_displacement_only_is_a_shaker_log_without_normal() -> None:
    log = parse_log_text(TEXT)
    assert log.kind == "shaker" and log.normal is None
    assert log.provenance["normal_force"] == {"source": "none", "value_N": None}


@pytest.mark.parametrize("value", ["5 N", "5N", "500 gf", 5.0])
def test_normal_load_option_gives_a_constant(value) -> None:
    log = parse_log_text(TEXT, options=ReadOptions(normal_load=value))
    expected = 0.5 * 9.80665 if value == "500 gf" else 5.0
    assert log.normal is not None and log.normal[0] == pytest.approx(expected)
    assert log.provenance["normal_force"] == {
        "source": "option",
        "value_N": pytest.approx(expected),
    }


@pytest.mark.parametrize("value", ["5", "5 kg", "-5 N", "0 N", "abc", True])
def test_bad_normal_load_option(value) -> None:
    with pytest.raises(LogFormatError, match="normal_load"):
        ReadOptions(normal_load=value)


def test_option_replaces_metadata_and_says_so() -> None:
    log = parse_log_text("# normal_load [N]: 40\n" + TEXT, options=ReadOptions(normal_load="5 N"))
    assert log.meta["normal_load"] == 5.0
    assert log.warnings == ("--normal-load 5 N replaces the log's normal_load 40 N",)


def test_a_column_wins_over_the_option() -> None:
    header, *rows = TEXT.strip().split("\n")
    text = "\n".join([header + ",normal_force [N]", *(row + ",40" for row in rows)]) + "\n"
    log = parse_log_text(text, options=ReadOptions(normal_load="5 N"))
    assert log.provenance["normal_force"]["source"] == "column"
    assert log.provenance["normal_force"]["value_N"] == pytest.approx(40.0)
    assert "ignored" in log.warnings[0]


def test_metadata_is_the_source_when_the_log_says_it() -> None:
    log = parse_log_text("# normal_load [N]: 40\n" + TEXT)
    assert log.provenance["normal_force"] == {"source": "metadata", "value_N": 40.0}


def test_a_log_without_normal_force_fits_force_levels(tmp_path: Path) -> None:
    log = synth.shaker(
        "dahl", {"mu_c": 0.25, "sigma0": 1e5, "alpha": 1.0}, duration=1.0, normal_column=False
    )
    path = synth.write(log, tmp_path / "damper.csv")
    read = parse_log_text(path.read_text())
    assert read.normal is None
    assert prepare([read]).target == "force_level"
    with_load = parse_log_text(path.read_text(), options=ReadOptions(normal_load="40 N"))
    assert prepare([with_load]).target == "force"
