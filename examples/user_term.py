"""Fit a model that contains a user-defined term (examples/my_terms.py).

The truth has quadratic drag; the fit recovers its coefficient.
Run: ``python examples/user_term.py``.
"""

from pathlib import Path

from aotfit import synth
from aotfit.identify import fit
from aotfit.models import load_user_terms

load_user_terms(Path(__file__).with_name("my_terms.py"))
truth = {"mu_c": 0.2, "mu_s": 0.28, "v_s": 1e-3, "delta": 1.0, "c_q": 4e4}
log = synth.tribometer("stribeck+quadratic_drag", truth, seed=1, stage_duration=20.0)
res = fit("stribeck+quadratic_drag", [log], seed=0)
c_q = res.params["c_q"]
print(f"c_q = {c_q.value:.4g} ± {c_q.stderr:.2g} {c_q.unit} (truth {truth['c_q']:g})")
assert abs(c_q.value / truth["c_q"] - 1) < 0.05
