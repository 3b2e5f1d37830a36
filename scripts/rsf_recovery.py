"""Known-truth recovery of rate-and-state through the spring-slider (docs/models.md).

Random truths (a, b, D_c, k) and noise seeds; each synthetic velocity-step log
(aotfit.synth_rsf) is fitted twice: with the rig stiffness given in the log's metadata
(``coulomb+rate_state``) and with it fitted (``coulomb+rate_state+rig_stiffness``, the
stiffness withheld). Prints one JSON object: every case's relative errors and the worst
and median over the cases.

    python scripts/rsf_recovery.py --truths 4 --seeds 3
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from aotfit.identify import fit
from aotfit.models import parse_spec
from aotfit.synth_rsf import SpringSlider, velocity_step_log


def random_truth(rng: np.random.Generator) -> SpringSlider:
    """a 0.005–0.015, b 0.005–0.015, D_c 5–50 µm (log-uniform), k stable by a factor 2."""
    a = float(rng.uniform(0.005, 0.015))
    b = float(rng.uniform(0.005, 0.015))
    d_c = float(np.exp(rng.uniform(np.log(5e-6), np.log(50e-6))))
    k_crit = max(b - a, 0.0) / d_c
    k = float(np.exp(rng.uniform(np.log(max(1e3, 2 * k_crit)), np.log(max(1e4, 4 * k_crit)))))
    return SpringSlider(a=a, b=b, d_c=d_c, k=k, mu0=0.6, v0=1e-6)


def case(truth: SpringSlider, seed: int, coupling: str) -> dict:
    """Fit one synthetic log; ``coupling`` is ``"given"`` or ``"fitted"``."""
    test = velocity_step_log(
        truth,
        slip_per_step=max(200e-6, 10 * truth.d_c),
        dt=0.1,
        noise_x=0.2e-6,
        noise_mu=2e-4,
        give_stiffness=coupling == "given",
        seed=seed,
    )
    spec = "coulomb+rate_state" + ("+rig_stiffness" if coupling == "fitted" else "")
    res = fit(parse_spec(spec), [test.log], seed=seed)
    out = {
        "coupling": coupling,
        "seed": seed,
        "truth": truth.to_dict(),
        "rmse": res.metrics["rmse"],
    }
    for name, true in (("a", truth.a), ("b", truth.b), ("d_c", truth.d_c)) + (
        (("k_rig", truth.k),) if coupling == "fitted" else ()
    ):
        p = res.params[name]
        out[name] = {"value": p.value, "stderr": p.stderr, "rel_error": (p.value - true) / true}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--truths", type=int, default=4)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--truth-seed", type=int, default=2026)
    args = ap.parse_args()
    rng = np.random.default_rng(args.truth_seed)
    truths = [random_truth(rng) for _ in range(args.truths)]
    cases = [
        case(tr, seed, coupling)
        for coupling in ("given", "fitted")
        for tr in truths
        for seed in range(args.seeds)
    ]
    summary = {}
    for coupling in ("given", "fitted"):
        sel = [c for c in cases if c["coupling"] == coupling]
        summary[coupling] = {
            n: {
                "worst_abs_rel_error": max(abs(c[n]["rel_error"]) for c in sel),
                "median_abs_rel_error": float(np.median([abs(c[n]["rel_error"]) for c in sel])),
            }
            for n in ("a", "b", "d_c")
        }
    print(json.dumps({"cases": cases, "summary": summary}, indent=1))


if __name__ == "__main__":
    main()
