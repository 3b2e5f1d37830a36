#!/usr/bin/env python
"""Test ``aotfit plan`` by simulation (the figures of docs/plan.md, "Does a plan hold?").

Two studies, each trial a fit of the logs plus one log made to the plan
(:func:`aotfit.plan.check.simulate`: the plan's stages, the logs' within-log noise,
a new specimen level scattered by 1 %), fitted together with stribeck+viscous:

* ``bundled``: the three G105/OBM/shale logs, whose truth is in datasets/logs/truth.json
  (c_v = 20 N·s/m); the plan is made once, the planned log is drawn for several seeds;
* ``random``: for each of several c_v truths drawn log-uniformly in 5–80 N·s/m, three
  replicate logs are made as scripts/make_datasets.py makes the bundled ones (13 stages
  0.1–6 mm/s of 12 s, 20 Hz, 3 mm stroke, 0.5 % noise, 1 % replicate scatter), the plan
  is made from them, and the planned log is drawn for several seeds.

Each is run at the rig limits given (``--max-speed``, mm/s, default the field speed).

Usage: ``python scripts/plan_simulation.py [--seeds 5] [--truths 4] [--max-speed 300]
[--target 0.2] [--json]``.
"""

from __future__ import annotations

import argparse
import glob
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))

import make_datasets as md  # noqa: E402

from aotfit import synth  # noqa: E402
from aotfit.logs import read_logs  # noqa: E402
from aotfit.plan import plan  # noqa: E402
from aotfit.plan.check import simulate  # noqa: E402

MODEL = "stribeck+viscous"
FIELD_SPEED = 0.3  # [m/s]
COMBO = "G105_OBM_shale"


def bundled_truth() -> dict[str, float]:
    """The G105/OBM/shale truth: the replicates' mean levels, their shared shape and c_v."""
    rows = [
        r
        for r in json.loads((ROOT / "datasets/logs/truth.json").read_text())
        if r["file"].startswith(f"tribometer/{COMBO}_")
    ]
    keys = rows[0]["truth"].keys()
    return {k: float(np.mean([r["truth"][k] for r in rows])) for k in keys}


def bundled_logs():
    return read_logs(sorted(glob.glob(str(ROOT / f"datasets/logs/tribometer/{COMBO}_r*.csv"))))


def replicate_logs(truth: dict[str, float], seed: int, n: int = 3):
    """Three logs of the bundled protocol from ``truth``, levels scattered by 1 %."""
    rng = np.random.default_rng(seed)
    logs = []
    for rep in range(n):
        f = 1.0 + md.REPLICATE_SCATTER * rng.standard_normal()
        p = dict(truth, mu_c=truth["mu_c"] * f, mu_s=truth["mu_s"] * f)
        logs.append(
            synth.tribometer(
                MODEL,
                p,
                seed=seed * 100 + rep,
                stage_duration=md.STAGE_DURATION,
                rate=md.RATE,
                stroke=md.STROKE,
                normal_load=md.NORMAL_LOAD,
                noise=md.NOISE,
                include_position=False,
                meta={"replicate": rep + 1},
            )
        )
    return logs


def trial_rows(pl, logs, truth, seeds):
    """Trials of the plan's model and of the model + replicate (the plan's assumption)."""
    entry = next((p for p in pl.params if p.name == "c_v"), None)
    if entry is None or entry.plan is None:
        return [], entry
    rows = []
    for model in (MODEL, MODEL + "+replicate"):
        rows += [t.to_dict() for t in simulate(pl, logs, truth, "c_v", seeds=seeds, model=model)]
    return rows, entry


def run(seeds: int, truths: int, max_speed: float | None, target: float) -> dict:
    t0 = time.perf_counter()
    out = {
        "model": MODEL,
        "field_speed_mm_s": 1e3 * FIELD_SPEED,
        "target": target,
        "max_speed_mm_s": None if max_speed is None else 1e3 * max_speed,
        "studies": [],
    }
    logs = bundled_logs()
    truth = bundled_truth()
    pl = plan(MODEL, logs, FIELD_SPEED, target=target, max_speed=max_speed)
    rows, entry = trial_rows(pl, logs, truth, range(seeds))
    out["studies"].append(_study("bundled", truth["c_v"], entry, rows))
    rng = np.random.default_rng(2026)
    for i in range(truths):
        c_v = float(np.exp(rng.uniform(np.log(5.0), np.log(80.0))))
        tr = dict(truth, c_v=c_v)
        lg = replicate_logs(tr, seed=10 + i)
        pl = plan(MODEL, lg, FIELD_SPEED, target=target, max_speed=max_speed)
        rows, entry = trial_rows(pl, lg, tr, range(seeds))
        out["studies"].append(_study(f"random c_v {c_v:.3g}", c_v, entry, rows))
    out["summary"] = {}
    for model in (MODEL, MODEL + "+replicate"):
        trials = [t for s in out["studies"] for t in s["trials"] if t["model"] == model]
        errs = np.array([t["rel_error"] for t in trials])
        ratio = [t["rel_error"] / t["rel_stderr_expected"] for t in trials]
        fit_ratio = [
            t["rel_stderr_fit"] / t["rel_stderr_expected"]
            for t in trials
            if t["rel_stderr_fit"] is not None
        ]
        out["summary"][model] = {
            "trials": len(trials),
            "within_target": int(np.sum(errs <= target)),
            "rel_error_median": float(np.median(errs)) if errs.size else None,
            "rel_error_max": float(np.max(errs)) if errs.size else None,
            "rms_rel_error_over_expected": float(np.sqrt(np.mean(np.square(ratio))))
            if ratio
            else None,
            "fit_rel_stderr_over_expected_median": float(np.median(fit_ratio))
            if fit_ratio
            else None,
        }
    out["elapsed_s"] = time.perf_counter() - t0
    return out


def _study(label, c_v, entry, rows):
    return {
        "study": label,
        "c_v_truth": c_v,
        "rel_stderr_now": None if entry is None else entry.rel_stderr_now,
        "plan": None if entry is None or entry.plan is None else entry.plan.to_dict(),
        "reason": None if entry is None else entry.reason,
        "trials": rows,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--truths", type=int, default=4)
    ap.add_argument("--max-speed", type=float, default=None, help="mm/s")
    ap.add_argument("--target", type=float, default=0.2)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    res = run(a.seeds, a.truths, None if a.max_speed is None else 1e-3 * a.max_speed, a.target)
    if a.json:
        print(json.dumps(res, indent=1))
        return
    for s in res["studies"]:
        p = s["plan"]
        design = "none" if p is None else f"{p['speeds_mm_s']} mm/s × {p['stage_s']:g} s"
        exp = "-" if p is None else f"{p['rel_stderr_expected']:.3g}"
        now = s["rel_stderr_now"]
        print(
            f"{s['study']}: now {'-' if now is None else f'{now:.3g}'}, plan {design}, "
            f"expected {exp}"
        )
        for model in (MODEL, MODEL + "+replicate"):
            tr = [t for t in s["trials"] if t["model"] == model]
            if not tr:
                continue
            errs = [t["rel_error"] for t in tr]
            fits = [t["rel_stderr_fit"] for t in tr if t["rel_stderr_fit"] is not None]
            print(
                f"  {model}: |err| median {np.median(errs):.3g} max {np.max(errs):.3g}; "
                f"fit's rel se median {np.median(fits):.3g}"
            )
    for model, sm in res["summary"].items():
        print(
            f"{model}: {sm['within_target']} of {sm['trials']} within the target "
            f"{res['target']:g}; |err| median {sm['rel_error_median']:.3g}, max "
            f"{sm['rel_error_max']:.3g}; rms(|err| / expected) = "
            f"{sm['rms_rel_error_over_expected']:.3g}; fit's se / expected median "
            f"{sm['fit_rel_stderr_over_expected_median']:.3g}"
        )
    print(f"{res['elapsed_s']:.0f} s")


if __name__ == "__main__":
    main()
