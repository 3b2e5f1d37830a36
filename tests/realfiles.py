"""The published real measurements, bundled in datasets/real/ (see its README).

One place for their paths: the tests that read real data import them from here. The files
are part of the repository, so these tests run on every machine.
"""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BUNDLE = ROOT / "datasets" / "real"
RECIPROCATING = BUNDLE / "frictionmodels_test_data_2.txt"
"""FrictionModels.jl's example data: a reciprocating test, friction in the opposite sign."""
VELOCITY_STEP = BUNDLE / "velstep3_TR2_exp013_sepiolite.txt"
"""steadystate's demonstration data: a rock-friction velocity step, 0.2 -> 2 µm/s."""
SHARED = ROOT.parent / "shared" / "realdata"
"""Where the project's CI lays the same files beside the checkout (a user has none)."""
