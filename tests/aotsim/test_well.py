"""Well path: minimum curvature, arc interpolation, sections, survey files."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from aotsim.errors import CaseError
from aotsim.case.well import Well, minimum_curvature

DEG = math.pi / 180.0


def textbook_step(md1, i1, a1, md2, i2, a2):
    """Classical minimum-curvature step with the arccos dogleg (degrees in, metres out)."""
    i1, a1, i2, a2 = (x * DEG for x in (i1, a1, i2, a2))
    cos_b = math.cos(i2 - i1) - math.sin(i1) * math.sin(i2) * (1 - math.cos(a2 - a1))
    beta = math.acos(max(-1.0, min(1.0, cos_b)))
    rf = 1.0 if beta == 0 else 2 / beta * math.tan(beta / 2)
    half = (md2 - md1) / 2 * rf
    dn = half * (math.sin(i1) * math.cos(a1) + math.sin(i2) * math.cos(a2))
    de = half * (math.sin(i1) * math.sin(a1) + math.sin(i2) * math.sin(a2))
    dv = half * (math.cos(i1) + math.cos(i2))
    return dv, dn, de, beta


def test_vertical_to_build_matches_circular_arc():
    # 500 m vertical, then a 60 deg build over 400 m: R = 400 / (pi/3).
    theta, arc = 60 * DEG, 400.0
    radius = arc / theta
    well = Well.from_stations([0, 500, 500 + arc], [0, 0, theta], [0, 0, 0])
    assert well.tvd[-1] == pytest.approx(500 + radius * math.sin(theta), rel=1e-12)
    assert well.north[-1] == pytest.approx(radius * (1 - math.cos(theta)), rel=1e-12)
    assert well.east[-1] == pytest.approx(0.0, abs=1e-9)
    # Along the arc, position is exact too (not only at stations).
    s = 500 + 0.3 * arc
    assert well.tvd_at(s) == pytest.approx(500 + radius * math.sin(0.3 * theta), rel=1e-12)
    assert well.curvature(s) == pytest.approx(theta / arc, rel=1e-12)


def test_3d_step_matches_textbook_formula():
    stations = [(1000.0, 12.0, 40.0), (1090.0, 27.5, 71.0), (1180.0, 33.0, 65.0)]
    md, inc, azi = (np.array(c) for c in zip(*stations))
    tvd, north, east, beta = minimum_curvature(md, inc * DEG, azi * DEG)
    for k in range(2):
        dv, dn, de, b = textbook_step(*stations[k], *stations[k + 1])
        assert tvd[k + 1] - tvd[k] == pytest.approx(dv, rel=1e-12)
        assert north[k + 1] - north[k] == pytest.approx(dn, rel=1e-12)
        assert east[k + 1] - east[k] == pytest.approx(de, rel=1e-12)
        assert beta[k] == pytest.approx(b, rel=1e-9)


def test_arc_end_equals_next_station():
    md = [0, 800, 950, 1200, 1500]
    inc = np.array([0, 0, 25, 61, 88]) * DEG
    azi = np.array([0, 0, 120, 150, 100]) * DEG
    well = Well.from_stations(md, inc, azi)
    just_below = np.array(md[1:], float) - 1e-7
    pos = well.position(just_below)
    assert np.allclose(pos, np.stack([well.north, well.east, well.tvd], 1)[1:], atol=1e-6)
    assert np.allclose(well.inclination(just_below), inc[1:], atol=1e-8)


def test_azimuth_wrap_350_to_10_is_plus_20_deg():
    well = Well.from_stations([0, 100, 200], [30 * DEG] * 3, [350 * DEG, 350 * DEG, 10 * DEG])
    # Dogleg of a 20 deg turn at 30 deg inclination, not of a 340 deg one.
    *_, b = textbook_step(100, 30, 350, 200, 30, 10)
    assert well.dogleg[1] == pytest.approx(b, rel=1e-9)
    nodes = well.nodes(1.0)
    turn = np.diff(np.unwrap(nodes.azi[nodes.s >= 100]))
    assert turn.sum() == pytest.approx(20 * DEG, rel=1e-9)
    assert np.all(nodes.dazi_ds[nodes.s > 100] > 0)
    assert well.azimuth(150.0) % (2 * math.pi) == pytest.approx(0.0, abs=1e-9) or well.azimuth(
        150.0
    ) == pytest.approx(2 * math.pi, abs=1e-9)
    assert well.east[-1] - well.east[1] == pytest.approx(0.0, abs=1e-9)  # symmetric about north


def test_dogleg_to_zero_limit():
    straight = Well.from_stations([0, 100], [20 * DEG, 20 * DEG], [45 * DEG, 45 * DEG])
    assert straight.dogleg[0] == 0.0
    assert straight.tvd[-1] == pytest.approx(100 * math.cos(20 * DEG), rel=1e-14)
    tiny = Well.from_stations([0, 100], [20 * DEG, 20 * DEG + 1e-9], [45 * DEG, 45 * DEG])
    assert np.isfinite(tiny.tvd).all()
    assert tiny.tvd[-1] == pytest.approx(straight.tvd[-1], abs=1e-6)
    assert tiny.inclination(50.0) == pytest.approx(20 * DEG + 0.5e-9, abs=1e-13)


def test_interpolated_inclination_mid_arc_is_slerp_not_linear():
    # Planar build 0 -> 60 deg: exactly 30 deg half way along the arc.
    well = Well.from_stations([0, 100, 300], [0, 0, 60 * DEG], [0, 0, 0])
    assert well.inclination(200.0) == pytest.approx(30 * DEG, rel=1e-12)
    # 3D arc: the mid-arc tangent bisects the two station tangents.
    w3 = Well.from_stations([0, 100], [10 * DEG, 80 * DEG], [0, 90 * DEG])
    t1 = np.array([math.sin(10 * DEG), 0, math.cos(10 * DEG)])
    t2 = np.array([0, math.sin(80 * DEG), math.cos(80 * DEG)])
    mid = (t1 + t2) / np.linalg.norm(t1 + t2)
    assert w3.inclination(50.0) == pytest.approx(math.acos(mid[2]), rel=1e-12)
    assert w3.azimuth(50.0) == pytest.approx(math.atan2(mid[1], mid[0]), rel=1e-12)
    assert abs(w3.inclination(50.0) - 45 * DEG) > 1e-3  # linear interpolation would say 45


def test_node_rates_are_consistent_with_curvature():
    well = Well.from_stations(
        [0, 500, 700, 1100], np.array([0, 0, 40, 75]) * DEG, np.array([0, 0, 60, 130]) * DEG
    )
    n = well.nodes(0.7)
    assert np.all(np.diff(n.s) <= 0.7 + 1e-12) and n.s[0] == 0 and n.s[-1] == 1100
    lhs = n.curvature**2
    rhs = n.dinc_ds**2 + np.sin(n.inc) ** 2 * n.dazi_ds**2
    assert np.allclose(lhs, rhs, rtol=1e-9, atol=1e-14)
    # Finite differences of the node inclination agree with dθ/ds.
    fd = np.gradient(n.inc, n.s)
    inside = (n.s > 510) & (n.s < 690)
    assert np.allclose(fd[inside], n.dinc_ds[inside], rtol=1e-4)


def test_sections_jhw_x_geometry():
    rate = 5 * DEG / 30
    well = Well.from_sections(
        kickoff_depth=3020, build_rate=rate, target_inclination=90 * DEG, total_depth=5520
    )
    radius = 1 / rate
    assert well.inclination(3560.0) == pytest.approx(90 * DEG, rel=1e-12)
    assert well.inclination(3559.0) < 90 * DEG
    assert well.inclination(3290.0) == pytest.approx(45 * DEG, rel=1e-12)
    assert well.tvd_at(5520.0) == pytest.approx(3020 + radius, rel=1e-12)
    assert well.north[-1] == pytest.approx(radius + (5520 - 3560), rel=1e-12)
    assert well.curvature(3300.0) == pytest.approx(rate, rel=1e-12)
    assert well.curvature(4000.0) == 0.0


def test_second_build_and_truncated_build():
    well = Well.from_sections(
        kickoff_depth=1000,
        build_rate=3 * DEG / 30,
        target_inclination=30 * DEG,
        total_depth=3000,
        second_kickoff_depth=1500,
        second_build_rate=4 * DEG / 30,
        second_target_inclination=60 * DEG,
    )
    assert well.inclination(1400.0) == pytest.approx(30 * DEG)
    assert well.inclination(1500 + 225.0) == pytest.approx(60 * DEG)
    short = Well.from_sections(
        kickoff_depth=1000, build_rate=3 * DEG / 30, target_inclination=60 * DEG, total_depth=1300
    )
    assert short.inc[-1] == pytest.approx(30 * DEG)
    with pytest.raises(CaseError, match="build_rate"):
        Well.from_sections(kickoff_depth=1000, build_rate=0, target_inclination=1, total_depth=2000)


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def test_survey_csv_units(tmp_path):
    metric = _write(
        tmp_path / "m.csv", "md [m],inc [deg],azi [deg]\n0,0,0\n1000,0,0\n1300,30,45\n1600,60,50\n"
    )
    ft = 1 / 0.3048
    imperial = _write(
        tmp_path / "ft.csv",
        "# comment\nMD [ft], Inc [rad], Azi [rad]\n"
        f"0,0,0\n{1000 * ft},0,0\n{1300 * ft},{30 * DEG},{45 * DEG}\n"
        f"{1600 * ft},{60 * DEG},{50 * DEG}\n",
    )
    a, b = Well.from_survey_csv(metric), Well.from_survey_csv(imperial)
    for k in ("md", "inc", "azi", "tvd", "north", "east"):
        assert np.allclose(getattr(a, k), getattr(b, k), rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize(
    ("text", "line", "what"),
    [
        ("md,inc,azi\n0,0,0\n100,0,0\n90,1,0\n", 4, "md"),
        ("md,inc,azi\n0,0,0\n100,181,0\n", 3, "inc"),
        ("md,azi\n0,0\n100,0\n", 1, "inc"),
        ("md,inc,azi\n0,0,0\n100,abc,0\n", 3, "inc"),
    ],
)
def test_survey_csv_errors_name_file_and_line(tmp_path, text, line, what):
    path = _write(tmp_path / "bad.csv", text)
    with pytest.raises(CaseError) as info:
        Well.from_survey_csv(path)
    err = info.value
    assert err.file == str(path) and err.line == line and err.key == what
    assert f"bad.csv:{line}" in str(err)


def test_tie_on_station_is_prepended():
    well = Well.from_stations([100, 200], [0, 10 * DEG], [0, 0])
    assert well.md[0] == 0 and well.md.size == 3
    assert well.to_dict()["md"] == [0.0, 100.0, 200.0]
