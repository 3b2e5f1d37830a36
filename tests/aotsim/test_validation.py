"""The studies' findings reproduced with the model (issue 5 §4); numbers in docs/validation.md.

Inputs: the bundled illustrative lab parameters (``datasets/logs/truth.json``,
stribeck+viscous per log, averaged over the replicates of a combination, lab
load n_ref = 40 N) and the JHW-X case with each fluid's own ``[fluids.*]``
damping. The JHW-X runs are shortened to Δs = 2 m (Δt with it); the steady
averaging rule of the solver (default ``steady_tol`` = 1 %) decides the settle
time. docs/validation.md gives the convergence checks (Δs = 0.6 m, tighter
steady tolerance) behind the conclusions asserted here. The assertions state
what the model gives, not what the studies found, where the two differ.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from aotsim import solver
from aotsim.case import load_case

ROOT = Path(__file__).resolve().parents[2]
JHWX = ROOT / "datasets" / "wells" / "jhw-x.toml"
SHORT = Path(__file__).parent / "data" / "short.toml"
DIAGNOSED = Path(__file__).parent / "data" / "diagnosed_fits.json"
sys.path.insert(0, str(ROOT / "scripts"))
from bundled_truth import bundled_sets  # noqa: E402  (scripts/: the bundled truth as sets)


def _run(case, pset=None, over=None, **kw):
    c = case.replace(over) if over else case
    return solver.run(c, pset, **kw)


def _tool_amplitude(r) -> float:
    j = int(np.argmin(np.abs(r.s - (r.s[-1] - 100.0))))
    return 0.5 * float(r.v_max[j] - r.v_min[j])


# --------------------------------------------------------------------------- (a)
def test_a_coulomb_threshold_and_vibration_length():
    """ΔWOB ≈ 0 below the sliding velocity; the vibrating part grows with F0 and as v falls."""
    case = load_case(SHORT).replace(
        {"friction.model": "coulomb", "friction.params": {"mu_c": 0.25}}
    )
    v = case.operation.rop
    rows = {}
    for f0 in (100.0, 5e3, 20e3):
        r = _run(case, over={"oscillator.force_amplitude": f0})
        rows[f0] = (r.delta_wob, r.vibration_length, _tool_amplitude(r), r)
    d_lo, l_lo, a_lo, r_lo = rows[100.0]
    d_mid, l_mid, a_mid, _ = rows[5e3]
    d_hi, l_hi, a_hi, _ = rows[20e3]
    seen = (
        f"F0 0.1/5/20 kN: tool amplitude {a_lo * 1e3:.2f}/{a_mid * 1e3:.1f}/"
        f"{a_hi * 1e3:.1f} mm/s vs v = {v * 1e3:.2f} mm/s; ΔWOB {d_lo:.2g}/{d_mid:.0f}/"
        f"{d_hi:.0f} N; vibration length {l_lo:.0f}/{l_mid:.0f}/{l_hi:.0f} m"
    )
    assert a_lo < v < a_mid, seen
    assert abs(d_lo) < 1e-6 * r_lo.friction_pre_total and l_lo == 0.0, seen
    assert d_mid > 0.01 * r_lo.friction_pre_total and d_hi > 2.0 * d_mid, seen
    assert l_hi > l_mid > 0.0, seen
    # lowering the sliding velocity lengthens the vibrating part, where the tool's amplitude
    # is a few times the sliding velocity (F0 = 1 kN; the study's regime)
    near = _run(case, over={"oscillator.force_amplitude": 1e3})
    slow = _run(case, over={"oscillator.force_amplitude": 1e3, "operation.rop": "5 m/h"})
    seen += (
        f"; F0 1 kN (amplitude {_tool_amplitude(near) * 1e3:.1f} mm/s), ROP 14.25 -> 5 m/h: "
        f"length {near.vibration_length:.0f} -> {slow.vibration_length:.0f} m, "
        f"ΔWOB {near.delta_wob:.0f} -> {slow.delta_wob:.0f} N"
    )
    assert v < _tool_amplitude(near) < 4 * v, seen
    assert slow.vibration_length > 1.2 * near.vibration_length, seen
    assert slow.delta_wob > near.delta_wob, seen


# --------------------------------------------------------------------------- (b)
def test_b_force_amplitude_beats_frequency():
    """×1.5 on F0 raises ΔWOB more than ×1.5 on f (short well, the G105/OBM/shale set)."""
    pset = bundled_sets()["G105/OBM/shale"]
    case = load_case(SHORT).for_fluid("OBM")
    base = _run(case, pset)
    amp = _run(case, pset, over={"oscillator.force_amplitude": 1.5 * 20e3})
    freq = _run(case, pset, over={"oscillator.frequency": 1.5 * 16.0})
    seen = (
        f"ΔWOB base (20 kN, 16 Hz) {base.delta_wob:.0f} N; F0 x1.5 {amp.delta_wob:.0f} N "
        f"({amp.delta_wob / base.delta_wob:.2f}x); f x1.5 {freq.delta_wob:.0f} N "
        f"({freq.delta_wob / base.delta_wob:.2f}x)"
    )
    assert all(r.settled for r in (base, amp, freq)), seen
    assert amp.delta_wob > 1.2 * base.delta_wob, seen
    assert amp.delta_wob - base.delta_wob > 2.0 * abs(freq.delta_wob - base.delta_wob), seen


# --------------------------------------------------------------------------- (c)
@pytest.fixture(scope="module")
def combo_rows():
    sets = bundled_sets()
    case = load_case(JHWX).replace({"numerics.ds": "2 m"})
    rows = {}
    for combo, pset in sorted(sets.items()):
        r = _run(case.for_fluid(combo.split("/")[1]), pset)
        rows[combo] = r
    return rows


@pytest.mark.slow
def test_c_fluids_rocks_steels(combo_rows):
    """What the model gives for the 12 combinations (the study: OBM > WBM everywhere)."""
    d = {c: r.delta_wob / 1e3 for c, r in combo_rows.items()}
    table = "; ".join(f"{c} {v:.1f} kN" for c, v in sorted(d.items()))
    assert all(r.settled for r in combo_rows.values()), table
    # 1. OBM > WBM for every steel-rock pair: OBM's lower interfacial damping c_v lets the
    #    vibration reach further (the study's finding, now in the bundled data)
    for steel in ("G105", "S135"):
        for rock in ("sandstone", "shale", "limestone"):
            obm, wbm = d[f"{steel}/OBM/{rock}"], d[f"{steel}/WBM/{rock}"]
            assert obm > 1.01 * wbm, f"{steel}/{rock}: OBM {obm:.1f} vs WBM {wbm:.1f}; {table}"
            lo, lw = (combo_rows[f"{steel}/{f}/{rock}"].vibration_length for f in ("OBM", "WBM"))
            assert lo > lw, f"{steel}/{rock}: vibration length OBM {lo:.0f} vs WBM {lw:.0f} m"
    # 2. ΔWOB hardly follows the friction level: mu_c 0.16..0.31 (x1.9), ΔWOB within 30 %
    lo, hi = min(d.values()), max(d.values())
    assert hi < 1.3 * lo, f"spread {lo:.1f}..{hi:.1f} kN; {table}"
    # 3. all far above the study's 2-10 kN (17.7 kN at most): 30 kN at 16 Hz on JHW-X
    assert lo > 25.0, table
    # 4. G105 and S135 differ little (S135's mu is 4 % higher)
    for rest in (
        "OBM/sandstone",
        "OBM/shale",
        "OBM/limestone",
        "WBM/sandstone",
        "WBM/shale",
        "WBM/limestone",
    ):
        g, s = d[f"G105/{rest}"], d[f"S135/{rest}"]
        assert abs(g - s) < 0.06 * g, f"{rest}: G105 {g:.1f} vs S135 {s:.1f} kN; {table}"


@pytest.mark.slow
def test_c_with_the_models_the_diagnosis_asks_for():
    """OBM > WBM with the fits aotfit diagnose asks for on the bundled logs (issue 9).

    ``tests/aotsim/data/diagnosed_fits.json`` (``scripts/diagnosed_fits.py``): each
    combination's three replicates fitted jointly with the model the majority of their
    one-by-one diagnoses from stribeck ask for; the verdicts are in each set's provenance.
    """
    from aotfit.diagnose import diagnose
    from aotfit.logs import read_log
    from aotsim.field.psets import read_sets

    sets = read_sets(None, str(DIAGNOSED)).latest  # the chosen set of each combination
    assert len(sets) == 12
    for combo, s in sets.items():
        asked = [d["suggested_model"] for d in s["provenance"]["extra"]["diagnosis"]]
        assert s["model"] == max(set(asked), key=asked.count), (combo, asked)
    # the recorded verdicts are today's diagnosis: one adequate and one viscous replicate,
    # diagnosed again here (the file would otherwise only be checked against itself)
    for combo, name in (("G105/OBM/shale", "G105_OBM_shale_r1.csv"),
                        ("G105/WBM/shale", "G105_WBM_shale_r1.csv")):  # fmt: skip
        (rec,) = [d for d in sets[combo]["provenance"]["extra"]["diagnosis"] if d["log"] == name]
        now = diagnose("stribeck", [read_log(ROOT / "datasets/logs/tribometer" / name)], seed=0)
        assert (now.verdict, now.suggested_model) == (rec["verdict"], rec["suggested_model"])
    assert {s["model"] for s in sets.values()} == {"stribeck", "stribeck+viscous"}
    case = load_case(JHWX).replace({"numerics.ds": "2 m", "numerics.dt": None})
    d = {}
    for combo, s in sorted(sets.items()):
        r = _run(case.for_fluid(s["fluid"]), s)
        assert r.settled, combo
        d[combo] = (r.delta_wob / 1e3, s["model"])
    table = "; ".join(f"{c} {v:.1f} kN ({m})" for c, (v, m) in sorted(d.items()))
    for steel in ("G105", "S135"):
        for rock in ("sandstone", "shale", "limestone"):
            obm, wbm = d[f"{steel}/OBM/{rock}"][0], d[f"{steel}/WBM/{rock}"][0]
            assert obm > 1.01 * wbm, f"{steel}/{rock}: OBM {obm:.1f} vs WBM {wbm:.1f}; {table}"


# --------------------------------------------------------------------------- (d)
@pytest.mark.slow
def test_d_placement_optimum():
    """Placement sweep on JHW-X: the optimum lies in the lateral near the bit, not in the build."""
    pset = bundled_sets()["G105/OBM/shale"]
    case = load_case(JHWX).replace({"numerics.ds": "2 m"}).for_fluid("OBM")
    dists = (100.0, 300.0, 800.0, 1600.0, 2400.0, 3200.0)
    res = {x: _run(case, pset, over={"oscillator.distance_from_bit": x}) for x in dists}
    d = {x: r.delta_wob / 1e3 for x, r in res.items()}
    seen = "; ".join(
        f"{x:.0f} m: {v:.1f} kN (L_vib {res[x].vibration_length:.0f} m)" for x, v in d.items()
    )
    best = max(d, key=d.get)
    # JHW-X: lateral from the bit up to 1960 m above it (s > 3560 m), build 1960..2500 m,
    # vertical above 2500 m from the bit
    assert best <= 1600.0, f"optimum at {best:.0f} m from the bit; {seen}"
    assert d[best] > 1.15 * d[2400.0], seen  # better than the tool in the build
    assert d[3200.0] < d[2400.0] and d[3200.0] < 0.5 * d[best], seen  # vertical: the worst
    assert d[300.0] > d[100.0], seen  # too close to the bit loses the lower side
