"""The tabulated Stribeck level (aotsim/solver/stribeck_table.py): error bound, twin, ends."""

from __future__ import annotations

import numpy as np
import pytest

from aotsim.case.friction import WallFriction
from aotsim.solver import kernels
from aotsim.solver import stribeck_table as st

# (mu_c, mu_s, v_s): a generic law, a bundled fit (G105/OBM/limestone), falling and
# rising laws at the fit bounds' edges
LAWS = [
    (0.2, 0.3, 1e-3),
    (0.1686, 0.2231, 0.001032),
    (0.3, 0.2, 0.1),
    (0.05, 0.6, 1e-5),
]
DELTAS = (0.2, 0.5, 1.0, 1.08, 1.4, 2.0, 3.0, 4.0)


def _exact(v, mu_c, mu_s, v_s, delta):
    return mu_c + (mu_s - mu_c) * np.exp(-np.power(v / v_s, delta))


@pytest.mark.parametrize("law", LAWS, ids=[f"{a}/{b}/{c}" for a, b, c in LAWS])
def test_table_meets_its_error_bound_on_a_dense_grid(law):
    mu_c, mu_s, v_s = law
    # 40 points per octave over 0.1 nm/s .. 1 km/s, the bins' edges, and v = 0
    v = np.concatenate([[0.0], np.logspace(-13, 3, 40 * 53 + 1)])
    for delta in DELTAS:
        tab = st.stribeck_table(mu_c, mu_s, v_s, delta)
        base, nt, sh = (int(x) for x in tab[:3])
        edges = (np.arange(base + 1, base + nt + 1, dtype=np.int64) << sh).view(np.float64)
        x = np.concatenate([v, edges, np.nextafter(edges, 0.0)])
        ref = _exact(x, mu_c, mu_s, v_s, delta)
        err = np.max(np.abs(st.table_mu_np(x, tab) - ref) / ref)
        assert err <= st.TABLE_REL_TOL, f"delta {delta}: relative error {err:.3g}"
        assert st.table_mu_np(np.array([0.0]), tab)[0] == mu_s
        assert st.table_mu_np(np.array([1e6]), tab)[0] == mu_c


def test_numba_lookup_equals_numpy_twin(rng):
    tab = st.stribeck_table(0.2, 0.3, 1e-3, 1.4)
    hdr = st.table_header(tab)
    v = np.concatenate([[0.0, 1e-300, 5e-324], 10 ** rng.uniform(-12, 2, 2000)])
    got = np.array([st.table_mu(x, tab, *hdr) for x in v])
    ref = st.table_mu_np(v, tab)
    # FMA contraction in the kernel: round-off only
    assert np.max(np.abs(got - ref) / ref) < 1e-15


def test_flat_law_and_fallback_to_the_exact_form(monkeypatch):
    flat = st.stribeck_table(0.25, 0.25, 1e-3, 1.4)
    assert np.all(st.table_mu_np(np.array([0.0, 1e-9, 1.0, 1e9]), flat) == 0.25)
    with pytest.raises(ValueError):
        st.stribeck_table(0.2, 0.3, 1e-3, 1.4, tol=1e-17)
    wf = WallFriction(model="stribeck", mu_c=0.2, mu_s=0.3, v_s=1e-3, delta=1.4)
    assert kernels._level_code(wf, True) == kernels.LEVEL_STRIBECK_TABLE
    assert kernels._level_code(wf, False) == kernels.LEVEL_STRIBECK
    one = WallFriction(model="stribeck", mu_c=0.2, mu_s=0.3, v_s=1e-3, delta=1.0)
    assert kernels._level_code(one, True) == kernels.LEVEL_STRIBECK1_FAST

    def no_table(*a, **k):
        raise ValueError("no table")

    monkeypatch.setattr(kernels, "stribeck_table", no_table)
    assert kernels._level_code(wf, True) == kernels.LEVEL_STRIBECK
    assert kernels._level_table(wf, True).shape == (12,)
