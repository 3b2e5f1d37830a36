#!/usr/bin/env python
"""Robustness of the global identification over random truths and seeds.

For every model, ``--truths`` random truths are drawn from the physical ranges
below (not from the parameter bounds: a Stribeck velocity of 1e-6 m/s on a
0.1–6 mm/s test is no truth anyone measures), a synthetic log is made from each
(seeded), and ``fit`` (pso+lsq) runs with the seed equal to the truth's index
(``--seeds`` more per truth on request). A fit *reaches the optimum* when its
rmse is at most 1.01 × the rmse of the truth itself on the same log (the truth
is a point the optimiser could have found; beating it is allowed).

Truth ranges (SI unless noted):

- tribometer (``stribeck``, ``stribeck+viscous``, ``stribeck+drift``): 13 stages
  0.1–6 mm/s of ``--stage-s`` seconds at 20 Hz, 40 N, noise 0.5 %;
  mu_c U(0.1, 0.45), mu_s = mu_c·U(1.05, 1.6), v_s log-U(0.2, 3) mm/s,
  delta U(0.5, 2), c_v U(5, 150) N·s/m, d_mu ±U(0.01, 0.06), tau log-U(60, 1200) s;
- shaker (``dahl``, ``dahl+viscous``, ``lugre``): 3 s at 2 kHz, f U(6, 12) Hz,
  A U(0.15, 0.4) mm, 40 N, noise 0.5 %, every other log starting from rest;
  mu_c U(0.1, 0.45), pre-sliding distance L/sigma0 log-U(5, 100) µm, alpha
  U(0.5, 2.5), c_v U(5, 150) N·s/m, sigma1 U(0, 60) N·s/m.

``--single`` also fits every truth with the pre-restart search (one swarm, one
local refinement from its best: ``n_local=1, max_rounds=1``) on the same log and
seed, so the table shows what the restarts buy and what they cost.

Prints a table and writes ``--out`` (JSON) with every fit. Usage::

    python scripts/bench_robustness.py --truths 50            # all six models
    python scripts/bench_robustness.py --models stribeck+viscous --truths 10 --seeds 3
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

MODELS = ("stribeck", "stribeck+viscous", "stribeck+drift", "dahl", "dahl+viscous", "lugre")
TRIBO = ("stribeck", "stribeck+viscous", "stribeck+drift")


def _loguniform(rng, lo, hi):
    return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))


def draw_truth(spec: str, rng: np.random.Generator) -> tuple[dict, dict]:
    """Random truth parameters and log settings for ``spec`` (ranges in the module docstring)."""
    p: dict[str, float] = {"mu_c": float(rng.uniform(0.1, 0.45))}
    if spec in TRIBO:
        p["mu_s"] = p["mu_c"] * float(rng.uniform(1.05, 1.6))
        p["v_s"] = _loguniform(rng, 2e-4, 3e-3)
        p["delta"] = float(rng.uniform(0.5, 2.0))
        settings: dict = {}
    else:
        distance = _loguniform(rng, 5e-6, 1e-4)
        p["sigma0"] = p["mu_c"] * 40.0 / distance
        if spec.startswith("dahl"):
            p["alpha"] = float(rng.uniform(0.5, 2.5))
        if spec == "lugre":
            p["sigma1"] = float(rng.uniform(0.0, 60.0))
        settings = {
            "frequency": float(rng.uniform(6.0, 12.0)),
            "amplitude": float(rng.uniform(1.5e-4, 4e-4)),
        }
    if "viscous" in spec:
        p["c_v"] = float(rng.uniform(5.0, 150.0))
    if "drift" in spec:
        p["d_mu"] = float(rng.choice([-1, 1]) * rng.uniform(0.01, 0.06))
        p["tau"] = _loguniform(rng, 60.0, 1200.0)
    return p, settings


def make_log(spec: str, truth: dict, settings: dict, index: int, stage_s: float):
    from aotfit import synth

    if spec in TRIBO:
        return synth.tribometer(spec, truth, stage_duration=stage_s, seed=index)
    start = "rest" if index % 2 else "sliding"
    return synth.shaker(spec, truth, seed=index, start=start, **settings)


def run(models, n_truths, seeds, stage_s, master_seed, single=False):
    from aotfit.data import prepare
    from aotfit.identify import fit
    from aotfit.models import parse_spec

    rows = []
    for spec in models:
        model = parse_spec(spec)
        rng = np.random.default_rng([master_seed, MODELS.index(spec) if spec in MODELS else 99])
        for i in range(n_truths):
            truth, settings = draw_truth(spec, rng)
            data = prepare([make_log(spec, truth, settings, i, stage_s)])
            r = model.evaluate(truth, data.series) - data.y
            truth_rmse = float(np.sqrt(np.mean(r**2)))
            for s in range(seeds):
                seed = i + 1000 * s
                t0 = time.perf_counter()
                res = fit(model, data, seed=seed)
                rows.append(
                    {
                        "model": spec,
                        "truth_index": i,
                        "seed": seed,
                        "truth": truth,
                        "ratio": res.metrics["rmse"] / truth_rmse,
                        "ok": bool(res.metrics["rmse"] <= 1.01 * truth_rmse),
                        "restarts": res.restarts,
                        "agree": res.agree,
                        "rounds": res.options["rounds"],
                        "elapsed_s": time.perf_counter() - t0,
                        "n": data.n,
                        "fitted": res.values,
                    }
                )
                if single:
                    t0 = time.perf_counter()
                    one = fit(model, data, seed=seed, n_local=1, max_rounds=1)
                    rows[-1]["single_ratio"] = one.metrics["rmse"] / truth_rmse
                    rows[-1]["single_ok"] = bool(one.metrics["rmse"] <= 1.01 * truth_rmse)
                    rows[-1]["single_elapsed_s"] = time.perf_counter() - t0
                flag = "ok " if rows[-1]["ok"] else "MISS"
                print(
                    f"{spec:18s} truth {i:3d} seed {seed:5d} {flag} rmse/truth "
                    f"{rows[-1]['ratio']:.4f}  restarts {res.restarts} agree {res.agree}  "
                    f"{rows[-1]['elapsed_s']:.2f} s",
                    flush=True,
                )
    return rows


def summary(rows) -> list[dict]:
    out = []
    for spec in dict.fromkeys(r["model"] for r in rows):
        rs = [r for r in rows if r["model"] == spec]
        ratios = np.array([r["ratio"] for r in rs])
        times = np.array([r["elapsed_s"] for r in rs])
        out.append(
            {
                "model": spec,
                "fits": len(rs),
                "reached": int(sum(r["ok"] for r in rs)),
                "worst_ratio": float(ratios.max()),
                "median_s": float(np.median(times)),
                "p90_s": float(np.quantile(times, 0.9)),
                "mean_restarts": float(np.mean([r["restarts"] for r in rs])),
                "extra_rounds": int(sum(r["rounds"] > 1 for r in rs)),
            }
        )
        if all("single_ok" in r for r in rs):
            single = np.array([r["single_elapsed_s"] for r in rs])
            out[-1]["single_reached"] = int(sum(r["single_ok"] for r in rs))
            out[-1]["single_worst_ratio"] = float(max(r["single_ratio"] for r in rs))
            out[-1]["cost_vs_single"] = float(np.median(times / single))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--models", nargs="*", default=list(MODELS))
    ap.add_argument("--truths", type=int, default=50)
    ap.add_argument("--seeds", type=int, default=1, help="fits per truth (seeds i + 1000·s)")
    ap.add_argument("--stage-s", type=float, default=60.0, help="tribometer stage duration [s]")
    ap.add_argument("--master-seed", type=int, default=2026)
    ap.add_argument("--out", type=Path, default=Path("robustness.json"))
    ap.add_argument("--single", action="store_true", help="also fit with one refinement")
    a = ap.parse_args()
    rows = run(a.models, a.truths, a.seeds, a.stage_s, a.master_seed, a.single)
    table = summary(rows)
    print(
        "\n| model | fits | reached the optimum | worst rmse/truth | median s | p90 s |"
        " mean restarts | fits that needed a 2nd round |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for t in table:
        print(
            f"| {t['model']} | {t['fits']} | {t['reached']}/{t['fits']} | {t['worst_ratio']:.4f} "
            f"| {t['median_s']:.2f} | {t['p90_s']:.2f} | {t['mean_restarts']:.1f} "
            f"| {t['extra_rounds']} |"
        )
    if a.single:
        print("\n| model | one refinement: reached | worst rmse/truth | restarts' time / one's |")
        print("|---|---|---|---|")
        for t in table:
            print(
                f"| {t['model']} | {t['single_reached']}/{t['fits']} "
                f"| {t['single_worst_ratio']:.4f} | {t['cost_vs_single']:.2f}× |"
            )
    a.out.write_text(json.dumps({"summary": table, "fits": rows}, indent=1) + "\n")
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
