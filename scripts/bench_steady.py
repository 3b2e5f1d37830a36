"""The steady rule on JHW-X (issue 10): the default rule against a tight reference run.

    .venv/bin/python scripts/bench_steady.py [--combos all] [--ref-tol 0.001] [--ref-time 400]
        [--out steady.json] [--reuse steady.json] [--params demo-out/parameter_sets.json]

For Coulomb (the case's μ = 0.25) and each of the twelve bundled stribeck fits
(``bench_solver.BUNDLED_STRIBECK``, the fits ``make demo`` makes, each run with
its fluid's ``[fluids.*]`` table, as ``aotsim wob`` does), two runs:

* the default rule (``steady_rule="extrapolate"``, ``steady_tol`` 0.01);
* the reference: the window rule (``steady_rule="window"``) with ``--ref-tol``
  and up to ``--ref-time`` simulated seconds. ``--ref-tol 1e-12 --ref-time 160``
  runs every reference to 160 s (the window rule never meets that tolerance).
  A run's window means keep fluctuating once steady (JHW-X WBM fits: ±0.3 % from
  one window to the next, a slow oscillation of the upper string's creep), so
  the reference value is the mean of the window means over the last
  ``--ref-mean`` fraction of the reference run (default the second half), with
  their standard deviation and the standard error of that mean (from five
  contiguous batches). A run that stops on its own before half its time (a
  tight tolerance met) is taken at its last window, as before.

``--params FILE`` takes each combination's law from a parameter-set export
instead (the latest set of each combination, as ``aotsim wob --params`` does):
``make demo``'s ``demo-out/parameter_sets.json`` holds the models the diagnosis
asks for (stribeck+replicate+viscous on the WBM combinations).

Reported per row: ΔWOB of both, the deviation, the simulated time and the wall
time of each, the vibration lengths. References are slow (minutes each on a
shared machine): ``--out`` stores every row as JSON, ``--reuse`` takes the
references from such a file instead of running them again.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from bench_solver import BUNDLED_STRIBECK, CASE, bundled_stribeck  # noqa: E402

from aotsim.case import load_case  # noqa: E402
from aotsim.solver import run  # noqa: E402


def late_mean(history, fraction: float) -> dict:
    """Mean, sd and standard error of the window means over the last ``fraction`` of a run.

    ``history``: the run's (t_end, ΔWOB, creep) per window. The standard error comes
    from five contiguous batches (the window means overlap, so they are not independent).
    """
    h = np.asarray(history, float)
    if h.size == 0:
        return {"mean_N": math.nan, "sd_N": math.nan, "se_N": math.nan, "windows": 0}
    t_end = h[-1, 0]
    late = h[h[:, 0] >= t_end * (1.0 - fraction), 1]
    batches = [b.mean() for b in np.array_split(late, 5) if b.size]
    se = float(np.std(batches, ddof=1) / math.sqrt(len(batches))) if len(batches) > 1 else math.nan
    return {
        "mean_N": float(late.mean()),
        "sd_N": float(late.std()),
        "se_N": se,
        "windows": int(late.size),
        "from_s": float(t_end * (1.0 - fraction)),
    }


def _one(case, combo: str, laws: dict | None = None, **kw) -> dict:
    if combo == "coulomb":
        c, wf = case, None
    else:
        law = laws[combo] if laws else bundled_stribeck(combo)
        c, wf = case.for_fluid(combo.split("/")[1]), law
    t = time.perf_counter()
    r = run(c, wf, **kw)
    return {
        "delta_wob_N": r.delta_wob,
        "delta_wob_window_N": r.delta_wob_window,
        "simulated_s": r.simulated_time,
        "wall_s": time.perf_counter() - t,
        "rule": r.steady_rule,
        "settled": r.settled,
        "creep": r.creep,
        "vibration_length_m": r.vibration_length,
        "history": [list(map(float, h)) for h in r.settle_history],
    }


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--combos", default="all", help="'all' or a comma list (coulomb, G105/OBM/shale …)"
    )
    ap.add_argument("--ref-tol", type=float, default=0.001)
    ap.add_argument("--ref-time", type=float, default=400.0)
    ap.add_argument("--out", help="write the rows as JSON")
    ap.add_argument("--reuse", help="take the references from this JSON (an --out file)")
    ap.add_argument("--params", help="laws from this parameter-set export (latest per combo)")
    ap.add_argument(
        "--ref-mean",
        type=float,
        default=0.5,
        help="the reference is the mean window over this last fraction of its run (0: last window)",
    )
    a = ap.parse_args(argv)
    laws = None
    if a.params:
        from aotsim.case.friction import from_parameter_set
        from aotsim.field.psets import read_sets

        latest = read_sets(None, a.params).latest
        laws = {c: from_parameter_set(s) for c, s in latest.items()}
        print("laws: " + ", ".join(f"{c} {s['model']}" for c, s in sorted(latest.items())))
    names = list(laws) if laws else list(BUNDLED_STRIBECK)
    combos = ["coulomb", *names] if a.combos == "all" else a.combos.split(",")
    case = load_case(CASE)
    old = {}
    if a.reuse:
        old = {r["combo"]: r["reference"] for r in json.load(open(a.reuse))["rows"]}
    rows = []
    print(
        f"{'':22s}{'ΔWOB default':>14s}{'reference':>12s}{'dev':>8s}{'sim s':>8s}{'ref s':>7s}"
        f"{'wall s':>8s}{'ref wall':>9s}{'vib m':>7s}{'ref vib':>8s}  rule"
    )
    for combo in combos:
        fast = _one(case, combo, laws)
        ref = old.get(combo) or _one(
            case,
            combo,
            laws,
            steady_rule="window",
            steady_tol=a.ref_tol,
            max_settle_time=a.ref_time,
        )
        stat = late_mean(ref.get("history", ()), a.ref_mean) if a.ref_mean > 0 else None
        long_run = ref["simulated_s"] >= 0.99 * a.ref_time
        ref_value = stat["mean_N"] if stat and long_run and stat["windows"] else ref["delta_wob_N"]
        dev = fast["delta_wob_N"] / ref_value - 1.0
        rows.append(
            {
                "combo": combo,
                "default": fast,
                "reference": ref,
                "reference_value_N": ref_value,
                "reference_late": stat,
                "deviation": dev,
            }
        )
        spread = (
            f"  ref sd {100 * stat['sd_N'] / ref_value:.2f}%"
            f" se {100 * stat['se_N'] / ref_value:.2f}%"
            if stat and long_run
            else ""
        )
        print(
            f"{combo:22s}{fast['delta_wob_N']:14.0f}{ref_value:12.0f}{100 * dev:+7.2f}%"
            f"{fast['simulated_s']:8.2f}{ref['simulated_s']:7.1f}{fast['wall_s']:8.1f}"
            f"{ref['wall_s']:9.1f}{fast['vibration_length_m']:7.0f}"
            f"{ref['vibration_length_m']:8.0f}  {fast['rule']}{spread}",
            flush=True,
        )
    worst = max(rows, key=lambda r: abs(r["deviation"]))
    longest = max(r["default"]["simulated_s"] for r in rows)
    print(
        f"worst deviation {100 * worst['deviation']:+.2f}% ({worst['combo']}); longest default run "
        f"{longest:.2f} s simulated; target: within 1 % in <= 20 s "
        f"({'met' if abs(worst['deviation']) <= 0.01 and longest <= 20 else 'NOT met'})"
    )
    if a.out:
        with open(a.out, "w") as fh:
            doc = {"ref_tol": a.ref_tol, "ref_time": a.ref_time, "rows": rows}
            json.dump(doc, fh, indent=1, default=lambda o: o.item())  # numpy scalars


if __name__ == "__main__":
    main()
