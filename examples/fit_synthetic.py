"""Make a synthetic tribometer log with a known truth, fit it, compare with the truth.

Run: ``python examples/fit_synthetic.py`` (about 2 s).
"""

from aotfit import synth
from aotfit.identify import fit
from aotfit.summary import format_fit

TRUTH = {"mu_c": 0.21, "mu_s": 0.29, "v_s": 1.1e-3, "delta": 1.0, "c_v": 60.0}

log = synth.tribometer(
    "stribeck+viscous",
    TRUTH,
    seed=7,
    stage_duration=30.0,
    meta={"steel": "G105", "fluid": "OBM", "rock": "shale", "replicate": 1},
)
result = fit("stribeck+viscous", [log], seed=0)
print(format_fit(result.to_dict()))
print()
print(f"{'param':<6} {'truth':>10} {'fitted':>10} {'error':>8}")
for name, true in TRUTH.items():
    p = result.params[name]
    err = (p.value - true) / true
    print(f"{name:<6} {true:>10.4g} {p.value:>10.4g} {err:>8.2%}")
    assert abs(err) < 0.03, f"{name} off by {err:.2%}"
