"""A noisy biaxial (double-direct shear) test as issue 20 describes it, synthetic:
2.3 -> 23 -> 229 µm/s at 75 and 100 MPa, ±25 µm displacement noise per sample over the
middle 60 % of the test, mu 0.51 at 75 MPa and 0.49 at 100 MPa, no velocity column and
no stiffness (aotfit.synth_rsf.biaxial_log)."""

from __future__ import annotations

import numpy as np
import pytest

from aotfit.diagnose import explain
from aotfit.synth_rsf import biaxial_log


@pytest.fixture(scope="module")
def test_log():
    return biaxial_log(seed=1, dt=5e-3)


def test_reads_without_unsigned_force_and_without_reversals(test_log):
    log = test_log.log
    vel = log.provenance["velocity"]
    assert vel["source"] == "derived" and vel["one_direction"] and vel["reversals"] == 0
    assert np.mean(np.diff(log.x) < 0) > 0.3  # differences flip sign at almost every sample
    assert np.all(log.friction > 0) and np.all(log.v >= 0)
    # each stage's speed within 10 % (stage means over its middle half)
    t = log.t
    for lo, hi, speed in ((20.0, 110.0, 2.3e-6), (133.0, 141.0, 23e-6), (288.6, 289.4, 229e-6)):
        m = (t > lo) & (t < hi)
        assert np.median(log.v[m]) == pytest.approx(speed, rel=0.1), (lo, hi)


@pytest.mark.slow
def test_diagnosis_names_load_and_shows_speed_not_presliding(test_log):
    """explain from coulomb: the normal-stress dependence first (the larger effect); the
    speed dependence shows in the candidate table (rate_state and stribeck each lower the
    BIC by more than 9e4 and the rmse from 448 N to 170 / 193 N) but does not count today:
    rate_state's blocked CV restarts the state at steady sliding in every held-out block
    (its CV rmse rises 45 %), and stribeck's refit cannot identify v_s and delta. Pre-sliding
    is not even tried (no reversal). This records the limit the issue 20 note states; when
    the CV carries the state into held-out blocks, the speed law must be named here."""
    exp = explain("coulomb", [test_log.log], seed=0, max_steps=2)
    named = [s.added for s in exp.steps if s.added]
    assert named[0] == "load_exponent", named
    assert "dahl" not in named and "lugre" not in named, named
    skipped = dict(exp.diagnoses[0].skipped)
    assert skipped["dahl"] == skipped["lugre"] == "no reversals to show pre-sliding"
    fit = next(d for d in exp.diagnoses if d.model == "coulomb+load_exponent").base
    assert fit.params["beta"].value == pytest.approx(test_log.extra["beta"], abs=0.03)
    after = next(d for d in exp.diagnoses if d.model == "coulomb+load_exponent")
    rows = {c["effect"]: c for c in after.candidates()}
    for effect in ("rate_state", "stribeck"):
        assert rows[effect]["tested"] and rows[effect]["delta_bic"] < -9e4, rows[effect]
        assert rows[effect]["rmse_after"] < 0.5 * after.metrics["rmse"], rows[effect]
    assert "CV rmse rose" in rows["rate_state"]["reason"], rows["rate_state"]
    assert "cannot identify" in rows["stribeck"]["reason"], rows["stribeck"]
