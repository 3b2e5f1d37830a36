#!/usr/bin/env python
"""Re-measure the review's figures of issue 9 on the bundled JHW-X case (docs/validation.md §3).

JHW-X at its own grid (Δs = 0.6 m, the study's Δt = 1.25e-4 s), the bundled
G105/OBM/shale set (stribeck+viscous, mean of the replicates' truth, n_ref 40 N,
fitted to 6 mm/s) with the case's ``[fluids.OBM]`` damping, unless a group says
otherwise. Groups (``--only`` takes name prefixes):

* ``nominal`` – the bundled set on the case as it is, with flags and model-form band;
* ``K_*`` – the excitation reading (pressure_pair, study) against the tool stiffness K
  (1e8, 1e7, 5e6, 2e6 N/m);
* ``no_viscous`` – c_v = 0; ``contact_frozen`` – N frozen at the steady tension's;
* ``stability`` – the chain's limit against the study's Δt;
* ``frequency_*`` 8 / 24 / 32 Hz, ``placement_*`` 200 / 500 m from the bit;
* ``combo_*`` – the 12 steel–fluid–rock combinations, each with its own fluid;
* ``shaker_stribeck_dahl`` – the review's shaker fit
  (tests/aotsim/data/shaker_stribeck_dahl.json), flags and band;
* ``find_*`` – findings (a)–(d) at the settings of tests/aotsim/test_validation.py
  (short.toml; JHW-X at Δs = 2 m), the 12 combinations with the bundled truth and with
  the models ``aotfit diagnose`` asks for (tests/aotsim/data/diagnosed_fits.json), bands;
* ``require_*`` – what would bring ΔWOB down to the study's 2–17.7 kN (one modelling
  choice or input at a time, then combinations);
* ``trips`` – ``hookload --calibrate`` on synthetic JHW-X trips (known μ, hidden 10 %
  weight error, hidden block weight).

Usage: ``nice .venv/bin/python scripts/review_figures.py [--out figures.json] [--only NAME ...]``
(about 40 min on two shared cores). Results are written after every run, so an
interrupted run keeps what it measured (``--resume`` skips names already in ``--out``).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
from bundled_truth import bundled_sets

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "datasets" / "wells" / "jhw-x.toml"
SHAKER = ROOT / "tests" / "aotsim" / "data" / "shaker_stribeck_dahl.json"
DIAGNOSED = ROOT / "tests" / "aotsim" / "data" / "diagnosed_fits.json"
SHORT = ROOT / "tests" / "aotsim" / "data" / "short.toml"
STEELS, FLUIDS, ROCKS = ("G105", "S135"), ("OBM", "WBM"), ("limestone", "sandstone", "shale")


def bundled_set(combo: str = "G105/OBM/shale") -> dict:
    """One combination's set (see :func:`bundled_sets`)."""
    return bundled_sets()[combo]


def with_params(pset: dict, **params: float) -> dict:
    """The set with some parameters replaced."""
    return {**pset, "params": {**pset["params"], **params}}


def _tool_amplitude(r: Any, case: Any) -> float:
    """Velocity amplitude [m/s] just above the tool (half the min..max range)."""
    s_tool = r.s[-1] - case.oscillator.distance_from_bit
    j = int(np.argmin(np.abs(r.s - (s_tool - 5.0))))
    return 0.5 * float(r.v_max[j] - r.v_min[j])


def trip_figures() -> dict[str, Any]:
    """hookload --calibrate on synthetic pick-up / slack-off trips of JHW-X (2 m grid)."""
    from aotsim.hookload.calibrate import TripPoints, calibrate, diagnose_trips
    from aotsim.case import load_case
    from aotsim.hookload.trip import elements, hook_load

    case = load_case(CASE, {"numerics.ds": "2 m"}, purpose="hookload")
    out: dict[str, Any] = {}
    for name, hidden in (
        ("known_mu_0.25", {}),
        ("weight_x1.10", {"weight": 1.10}),
        ("block_weight_150kN", {"offset": 150e3}),
    ):
        rng = np.random.default_rng(3)
        rows: dict[str, Any] = {"depth": [], "measured": [], "mode": [], "speed": None}
        for d in np.arange(1500.0, 5521.0, 200.0):
            el = elements(case, float(d))
            for mode, sign in (("trip_out", 1.0), ("trip_in", -1.0)):
                h = hook_load(el, sign, 0.25, **hidden) * (1.0 + 0.003 * rng.standard_normal())
                rows["depth"].append(float(d))
                rows["measured"].append(h)
                rows["mode"].append(mode)
        rows["depth"], rows["measured"] = np.array(rows["depth"]), np.array(rows["measured"])
        pts = TripPoints(case, rows)
        # the case's own mu (0.25) without calibration: the errors a user sees first
        own = {}
        for mode, sign in (("trip_out", 1.0), ("trip_in", -1.0)):
            sel = np.array([m == mode for m in rows["mode"]])
            model = np.array(
                [hook_load(elements(case, float(d)), sign, 0.25) for d in rows["depth"][sel]]
            )
            err = 100.0 * (model - rows["measured"][sel]) / rows["measured"][sel]
            own[mode] = {
                "mean_abs_pct": float(np.mean(np.abs(err))),
                "max_abs_pct": float(np.max(np.abs(err))),
                "bias_pct": float(np.mean(err)),
            }
        cal = calibrate(pts)
        dg = diagnose_trips(pts, cal)
        out[name] = {
            "case_mu_errors": own,
            "calibration": cal,
            "verdict": dg["verdict"],
            "one_mu": dg.get("one_mu"),
            "findings": dg["findings"],
        }
    return out


def findings(go: Any, sets: dict, base: Any) -> None:
    """Findings (a)-(d) at the settings of tests/aotsim/test_validation.py, with bands."""
    from aotsim.case import load_case

    go("case_coulomb", p=None, on=base)  # the case's own [friction] (docs/solver.md)
    short = load_case(SHORT)
    coul = short.replace({"friction.model": "coulomb", "friction.params": {"mu_c": 0.25}})
    for f0 in (100.0, 1e3, 5e3, 20e3):
        go(f"find_a_F0_{f0 / 1e3:g}kN", {"oscillator.force_amplitude": f0}, p=None, on=coul,
           band=f0 == 20e3)  # fmt: skip
    go("find_a_F0_1kN_rop5", {"oscillator.force_amplitude": 1e3, "operation.rop": "5 m/h"},
       p=None, on=coul)  # fmt: skip
    obm = sets["G105/OBM/shale"]
    sh = short.for_fluid("OBM")
    go("find_b_short_base", p=obm, on=sh, band=True)
    go("find_b_short_F0x1.5", {"oscillator.force_amplitude": 30e3}, p=obm, on=sh)
    go("find_b_short_fx1.5", {"oscillator.frequency": 24.0}, p=obm, on=sh)
    coarse = base.replace({"numerics.ds": "2 m", "numerics.dt": None})
    go("find_b_jhwx2m_F0x1.5", {"oscillator.force_amplitude": 45e3}, p=obm,
       on=coarse.for_fluid("OBM"))  # fmt: skip
    go("find_b_jhwx2m_fx1.5", {"oscillator.frequency": 24.0}, p=obm, on=coarse.for_fluid("OBM"))
    for combo in sorted(sets):
        go(f"find_c_2m_{combo}", p=sets[combo], on=coarse.for_fluid(combo.split("/")[1]))
    if DIAGNOSED.exists():
        doc = json.loads(DIAGNOSED.read_text())
        for s in doc["sets"]:
            combo = f"{s['steel']}/{s['fluid']}/{s['rock']}"
            go(f"find_c_diag_2m_{combo}", p=s, on=coarse.for_fluid(s["fluid"]), band=True)
    for d in (50.0, 100.0, 200.0, 300.0, 500.0, 800.0, 1200.0, 1600.0, 2000.0, 2400.0,
              2800.0, 3200.0):  # fmt: skip
        go(f"find_d_2m_{d:.0f}m", {"oscillator.distance_from_bit": d}, p=obm,
           on=coarse.for_fluid("OBM"), band=d == 300.0)  # fmt: skip


def main() -> None:
    from aotsim import solver
    from aotsim.field.answer import field_notes, flags_for
    from aotsim.case import load_case
    from aotsim.cli.common import run_band
    from aotsim.case.friction import from_case_friction, from_parameter_set

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="review_figures.json")
    ap.add_argument("--only", nargs="*", default=None)
    ap.add_argument("--resume", action="store_true", help="skip names already in --out")
    args = ap.parse_args()
    base = load_case(CASE)
    case = base.for_fluid("OBM")
    sets = bundled_sets()
    pset = sets["G105/OBM/shale"]
    path = Path(args.out)
    out: dict = json.loads(path.read_text()) if args.resume and path.exists() else {}

    def wanted(name: str) -> bool:
        if name in out:
            return False
        return not args.only or any(name.startswith(o) for o in args.only)

    def save() -> None:
        path.write_text(json.dumps(out, indent=1, default=float) + "\n")

    def go(name, over=None, p=pset, band=False, on=None, **opts):
        if not wanted(name):
            return
        t0 = time.perf_counter()
        c = (on or case).replace(over) if over else (on or case)
        try:
            r = solver.run(c, p, **opts)
        except ValueError as exc:
            out[name] = {"error": " ".join(str(exc).split()), "overrides": over}
            print(name, json.dumps(out[name]), flush=True)
            save()
            return
        row = {
            "overrides": over,
            "options": opts,
            "delta_wob_kN": r.delta_wob / 1e3,
            "vibration_length_m": r.vibration_length,
            "settled": r.settled,
            "window_s": list(r.window),
            "dt_s": r.dt,
            "dt_max_s": r.dt_max,
            "wall_speed_mm_s": r.wall_speed * 1e3,
            "tool_amplitude_mm_s": _tool_amplitude(r, c) * 1e3,
            "friction_pre_kN": r.friction_pre_total / 1e3,
            "hookload_kN": [r.hookload_pre / 1e3, r.hookload_avg / 1e3],
            "delta_wob_simulated_kN": None
            if r.delta_wob_simulated is None
            else r.delta_wob_simulated / 1e3,
            "steady_rule": getattr(r, "steady_rule", None),
            "delta_wob_window_kN": None
            if getattr(r, "delta_wob_window", None) is None
            else r.delta_wob_window / 1e3,
            "tool_balance_ok": r.tool_balance_ok,
            "tool_balance_residual_N": r.tool_balance_residual,
        }
        if r.normal_avg is not None:
            dn = np.abs(np.asarray(r.normal_avg) - np.asarray(r.normal))
            row["contact_change_max_N_m"] = float(np.max(dn))
            row["contact_range_N_m"] = [float(np.min(r.normal)), float(np.max(r.normal))]
        if band:
            wf = from_case_friction(c.friction) if p is None else from_parameter_set(p)
            flags = flags_for(p, wf, r.wall_speed)
            b, notes = run_band(c, wf, r.delta_wob, flags)
            row["band_kN"] = [b["low_N"] / 1e3, b["high_N"] / 1e3]
            row["band_cases_kN"] = {
                k["name"]: None if k["delta_wob_N"] is None else k["delta_wob_N"] / 1e3
                for k in b["cases"]
            }
            row["unidentified"] = [u["param"] for u in flags["unidentified"]]
            row["extrapolated"] = [e["param"] for e in flags["extrapolated"]]
            row["notes"] = field_notes(flags) + notes
        row["wall_s"] = time.perf_counter() - t0
        out[name] = row
        print(name, json.dumps(row, default=float), flush=True)
        save()

    # the review's list
    go("nominal", band=True)
    if wanted("stability"):
        pb = solver.problem_from_case(case, pset)
        out["stability"] = {"dt_max_s": pb.dt_max, "dt_s": pb.dt, "limit": pb.limit}
        print("stability", json.dumps(out["stability"]), flush=True)
        save()
    for k in (1e8, 1e7, 5e6, 2e6):
        for reading in ("pressure_pair", "study"):
            if k == 5e6 and reading == "pressure_pair":
                continue  # the nominal case
            go(f"K_{k:g}_{reading}", {"oscillator.stiffness": k, "oscillator.excitation": reading})
    go("no_viscous", p=with_params(pset, c_v=0.0))
    go("contact_frozen", update_contact=False)
    for f in (8, 24, 32):
        go(f"frequency_{f}Hz", {"oscillator.frequency": float(f)})
    for d in (200.0, 500.0):
        go(f"placement_{d:.0f}m", {"oscillator.distance_from_bit": d})
    for steel in STEELS:
        for rock in ROCKS:
            for fluid in FLUIDS:
                combo = f"{steel}/{fluid}/{rock}"
                if combo == "G105/OBM/shale":
                    continue  # the nominal run
                go(f"combo_{combo}", p=sets[combo], on=base.for_fluid(fluid))
    shaker = json.loads(SHAKER.read_text())["sets"][0]
    go("shaker_stribeck_dahl", p=shaker, band=True)
    if wanted("trips"):
        out["trips"] = trip_figures()
        print("trips", json.dumps(out["trips"], default=float), flush=True)
        save()

    # what would bring ΔWOB down to the study's 2-17.7 kN: one choice at a time
    study_reading = {"oscillator.excitation": "study", "oscillator.stiffness": 1e8}
    go("require_study_reading_K1e8", study_reading)
    go("require_contact_study", {"friction.contact": "study"})
    go("require_F0_10kN", {"oscillator.force_amplitude": 10e3})
    go("require_F0_7.5kN", {"oscillator.force_amplitude": 7.5e3})
    go("require_F0_5kN", {"oscillator.force_amplitude": 5e3})
    go("require_K_3e7_pressure_pair", {"oscillator.stiffness": 3e7})
    c_v = pset["params"]["c_v"]
    for k in (2, 4, 8):
        go(f"require_c_v_x{k}", p=with_params(pset, c_v=k * c_v))
    go("require_tool_damping_2e4", {"oscillator.damping": 2e4})
    go("require_tool_damping_1e5", {"oscillator.damping": 1e5, "numerics.dt": None})
    go("require_force_mode", mode="force")
    # the study's own choices together: its reading with a stiff tool, N = q sin(theta)
    go("require_study_reading_contact_study", {**study_reading, "friction.contact": "study"})
    findings(go, sets, base)
    save()


if __name__ == "__main__":
    main()
