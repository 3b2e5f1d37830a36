"""The study's statements (aotsim.field.study) and docs/validation.md's "Against the study".

The table on the page is rendered by ``scripts/against_study.py`` from
``tests/aotsim/data/against_study.json``: the page is checked against the file, and the
file against a fresh run of the study case's top combination.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from aotsim.field.study import check_ratio, check_rising, check_table

HERE = Path(__file__).parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
import against_study  # noqa: E402

STORED = json.loads(against_study.OUT.read_text(encoding="utf-8"))


def _rows(values: dict[str, tuple[float, float]]) -> list[dict]:
    return [
        {"combo": c, "indices": {"net_N": n, "static_to_dynamic_N": s}}
        for c, (n, s) in values.items()
    ]


def _study_like() -> dict[str, tuple[float, float]]:
    """A table that holds every statement: G105/OBM/shale 17.7 kN, the rest 2–10 kN."""
    out = {}
    for steel, scale in (("G105", 1.0), ("S135", 0.95)):
        for fluid, base in (("OBM", 8.0), ("WBM", 5.0)):
            for rock, k in (("shale", 1.0), ("sandstone", 0.8), ("limestone", 0.6)):
                v = base * k * scale * 1e3
                out[f"{steel}/{fluid}/{rock}"] = (v, v)
    out["G105/OBM/shale"] = (17.7e3, 17.7e3)
    return out


def _held(verdicts, statement, index="static_to_dynamic") -> bool:
    (v,) = [v for v in verdicts if v.statement.startswith(statement) and v.index == index]
    return v.held


def test_a_table_like_the_study_holds_every_statement():
    got = check_table(_rows(_study_like()))
    assert len(got) == 2 * 6 and all(v.held for v in got), [v for v in got if not v.held]


def _s135_scaled(k: float) -> dict[str, tuple[float, float]]:
    """Every S135 row but OBM/shale at k × its G105 row."""
    v = _study_like()
    return {
        c.replace("G105/", "S135/"): (k * n, k * s)
        for c, (n, s) in v.items()
        if c.startswith("G105/") and c != "G105/OBM/shale"
    }


@pytest.mark.parametrize(
    "change,statement",
    [
        ({"S135/OBM/shale": (18e3, 18e3)}, "G105/OBM/shale gives the largest"),
        ({"G105/OBM/shale": (40e3, 40e3)}, "its ΔWOB is 17.7 kN"),
        ({"G105/WBM/limestone": (1.0e3, 1.0e3)}, "the other combinations give 2–10 kN"),
        ({"S135/WBM/shale": (7.7e3, 7.7e3)}, "OBM gives more ΔWOB than WBM"),
        ({"S135/OBM/limestone": (8e3, 8e3)}, "shale gives the most ΔWOB"),
        (_s135_scaled(0.8), "S135 gives slightly less than G105"),  # 20 % below
        (_s135_scaled(1.02), "S135 gives slightly less than G105"),  # above
    ],
)
def test_each_statement_fails_when_its_pattern_breaks(change, statement):
    values = _study_like() | change
    got = check_table(_rows(values))
    assert not _held(got, statement) and not _held(got, statement, "net")
    others = [v for v in got if not v.statement.startswith(statement)]
    # the change breaks only its own statement (the top one also moves the range)
    assert sum(not v.held for v in others) <= 2, [v for v in others if not v.held]


def test_a_missing_top_row_is_not_held_and_named():
    values = {k: v for k, v in _study_like().items() if k != "G105/OBM/shale"}
    got = check_table(_rows(values))
    assert not _held(got, "G105/OBM/shale gives the largest")
    assert any("no G105/OBM/shale row" in v.reason for v in got)


def test_force_against_frequency_and_the_frequency_trend():
    base = {"net": 40e3, "static_to_dynamic": 30e3}
    force = {"net": 55e3, "static_to_dynamic": 31e3}
    freq = {"net": 42e3, "static_to_dynamic": 35e3}
    got = {v.index: v.held for v in check_ratio(base, force, freq, 1.5)}
    assert got == {"net": True, "static_to_dynamic": False}
    series = [(8.0, {"net": 1.0, "static_to_dynamic": 2.0}), (16.0, base), (24.0, freq)]
    got = {v.index: (v.held, v.reason) for v in check_rising(series)}
    assert got["net"] == (True, "")
    assert got["static_to_dynamic"] == (True, "")
    got = {v.index: (v.held, v.reason) for v in check_rising(series + [(32.0, base)])}
    assert got["net"] == (False, "falls 24 → 32 Hz")


def test_the_page_shows_the_stored_measurement():
    text = against_study.DOC.read_text(encoding="utf-8")
    assert against_study.updated(text, STORED) == text, (
        "docs/validation.md 'Against the study' is stale: run "
        "python scripts/against_study.py --doc-only (or the full script after a model change)"
    )
    assert {r["combo"] for r in STORED["rows"]} == {
        f"{s}/{f}/{r}"
        for s in ("G105", "S135")
        for f in ("WBM", "OBM")
        for r in ("sandstone", "shale", "limestone")
    }


@pytest.mark.slow
def test_the_stored_measurement_is_todays_model():
    """G105/OBM/shale on the study case, run now, gives the stored indices (to 0.5 %)."""
    from aotsim.case import load_case
    from aotsim.field.psets import read_sets
    from aotsim.solver import run

    src = read_sets(None, str(ROOT / STORED["params"]))
    case = load_case(ROOT / STORED["case"]).for_fluid("OBM")
    assert case.wob_index == "static_to_dynamic" and case.oscillator.excitation == "study"
    res = run(case, src.latest["G105/OBM/shale"])
    stored = STORED["top"]["base"]
    for key in ("net", "static_to_dynamic"):
        assert res.indices[f"{key}_N"] == pytest.approx(stored[key], rel=5e-3), key
    assert res.delta_wob == res.indices["static_to_dynamic_N"]
