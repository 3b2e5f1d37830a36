"""Known-truth recovery of rate-and-state through the spring-slider (docs/models.md).

Random truths (a, b in 0.005–0.015, D_c 5–50 µm, a stable rig stiffness) and noise
seeds from aotfit.synth_rsf; acceptance: a and b within 10 %, D_c within 20 %, with the
stiffness given in the log and with it fitted. The full spread is measured by
scripts/rsf_recovery.py (docs/models.md quotes it).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
from rsf_recovery import case, random_truth  # noqa: E402

TRUTHS = [random_truth(np.random.default_rng(s)) for s in (11, 12)]


@pytest.mark.slow
@pytest.mark.parametrize("coupling", ["given", "fitted"])
@pytest.mark.parametrize("truth", TRUTHS, ids=["truth11", "truth12"])
@pytest.mark.parametrize("seed", [0, 1])
def test_spring_slider_truth_is_recovered(truth, seed, coupling):
    out = case(truth, seed, coupling)
    assert abs(out["a"]["rel_error"]) < 0.10, out
    assert abs(out["b"]["rel_error"]) < 0.10, out
    assert abs(out["d_c"]["rel_error"]) < 0.20, out
    for name in ("a", "b", "d_c"):
        assert out[name]["stderr"] is not None and np.isfinite(out[name]["stderr"])
    assert out["rmse"] < 1.5 * 2e-4  # at the friction noise: the model is the data's
