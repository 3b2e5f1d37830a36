"""The solver's fast Dahl/LuGre forms against the aotfit reference kernels (issue 10)."""

from __future__ import annotations

import numpy as np
import pytest

from aotfit.models.dynamic import dahl_step, lugre_force, lugre_step
from aotfit.models.fast import fast_exp, fast_log
from aotsim.solver.dynamic_sweeps import _sweep_dahl_staged, _sweep_lugre_staged
from aotsim.solver.dynamic_fast import (
    dahl1_step_fast,
    dahl1_step_fast_np,
    dahl_step_fast,
    dahl_step_fast_np,
    exp_estrin,
    exp_estrin_np,
    fast_log_v,
    fast_log_v_np,
    log_estrin,
    log_estrin_np,
    lugre_force_fast,
    lugre_force_fast_np,
    lugre_step_fast,
    lugre_step_fast_np,
)


def test_fast_log_v_is_fast_log_over_the_whole_range():
    x = np.concatenate([[0.0, -1.0, 1e-320, 1e-300], np.logspace(-300, 300, 6001)])
    v = np.array([fast_log_v(a) for a in x])
    assert np.array_equal(v, np.array([fast_log(a) for a in x]))
    assert np.array_equal(fast_log_v_np(x), v)
    pos = x[x >= 1e-300]
    assert np.max(np.abs(v[x >= 1e-300] - np.log(pos))) < 1e-9
    assert v[0] == v[1] == v[2] == v[3]  # clamped to 1e-300


def test_exp_estrin_over_the_whole_clamped_range():
    x = np.concatenate(
        [[-1e308, -800.0, -700.0, 700.0, 800.0, 1e308], np.linspace(-710, 710, 20001)]
    )
    v = np.array([exp_estrin(a) for a in x])
    inside = np.abs(x) <= 700.0
    assert np.max(np.abs(v[inside] / np.exp(x[inside]) - 1.0)) < 1e-8  # 7e-9: the Taylor truncation
    assert v[0] == v[1] == v[2] == exp_estrin(-700.0) > 0.0  # clamped below
    assert v[3] == v[4] == v[5] == exp_estrin(700.0) < np.inf  # clamped above
    assert exp_estrin(np.nan) == exp_estrin(-700.0)
    # Horner's fast_exp and the Estrin form differ by round-off only
    h = np.array([fast_exp(a) for a in x])
    assert np.max(np.abs(v / h - 1.0)) < 1e-15
    assert np.max(np.abs(exp_estrin_np(x) / v - 1.0)) < 1e-15


def test_log_estrin_over_the_whole_clamped_range():
    x = np.concatenate(
        [
            [0.0, -1.0, 1e-320, 1e-300, np.nan],
            np.logspace(-300, 308, 6081),
            1.0 + np.logspace(-16, -1, 300),
        ]
    )
    v = np.array([log_estrin(a) for a in x])
    pos = x >= 1e-300
    assert np.max(np.abs(v[pos] - np.log(x[pos]))) < 1e-9
    assert v[0] == v[1] == v[2] == v[3] == v[4] == log_estrin(1e-300)  # clamped to 1e-300
    assert np.max(np.abs(v - np.array([fast_log(a) for a in np.where(pos, x, 0.0)]))) < 1e-13
    assert np.max(np.abs(log_estrin_np(x) - v)) < 1e-13


def _inputs(rng, n=4000):
    level = rng.uniform(0.05, 2.0, n)
    force = level * rng.uniform(-1.5, 1.5, n)
    dx = rng.choice([-1.0, 1.0], n) * 10.0 ** rng.uniform(-12, -2, n)
    sigma0 = 10.0 ** rng.uniform(2, 6, n)
    return force, level, dx, sigma0


@pytest.mark.parametrize("alpha", [0.048, 0.5, 0.8, 0.941, 0.957, 1.0, 1.5, 2.0, 3.0])
def test_fast_dahl_matches_the_reference(rng, alpha):
    force, level, dx, sigma0 = _inputs(rng)
    # edge cases: no slip, no level, the force at the level (u = 0), a long slip
    force[:4] = [0.3, 0.3, 1.0, -0.5]
    level[:4] = [1.0, 0.0, 1.0, 1.0]
    dx[:4] = [0.0, 1e-4, 1e-4, 1.0]
    ref = np.array([dahl_step(*a, alpha) for a in zip(force, level, dx, sigma0)])
    if alpha == 1.0:
        fast = np.array([dahl1_step_fast(*a) for a in zip(force, level, dx, sigma0)])
        twin = dahl1_step_fast_np(force, level, dx, sigma0)
    else:
        fast = np.array([dahl_step_fast(*a, alpha) for a in zip(force, level, dx, sigma0)])
        twin = dahl_step_fast_np(force, level, dx, sigma0, alpha)
    scale = np.maximum(level, np.abs(force))
    # the final exp's truncation (< 7.1e-9 relative) on |u_new| ≤ 2.5: ≈ 1e-8
    assert np.max(np.abs(fast - ref) / scale) < 2e-8
    assert np.max(np.abs(twin - fast) / scale) < 1e-14
    assert fast[0] == 0.3 and fast[1] == 0.3 and fast[2] == 1.0


def test_fast_lugre_matches_the_reference(rng):
    force, level, dx, sigma0 = _inputs(rng)
    z = force / sigma0
    level[0], dx[1] = 0.0, 0.0
    with np.errstate(divide="ignore"):
        il = 1.0 / level
    ref = np.array([lugre_step(*a) for a in zip(z, level, dx, sigma0)])
    fast = np.array([lugre_step_fast(*a) for a in zip(z, level, il, dx, sigma0)])
    zs = np.maximum(level / sigma0, np.abs(z))
    assert np.max(np.abs(fast - ref) / zs) < 1e-8
    assert fast[0] == z[0] and fast[1] == z[1]
    assert np.max(np.abs(lugre_step_fast_np(z, level, il, dx, sigma0) - fast) / zs) < 1e-14
    v = rng.normal(0.0, 0.05, z.size)
    s1 = 10.0 ** rng.uniform(-3, 1, z.size)
    fr = np.array([lugre_force(*a) for a in zip(z, v, level, sigma0, s1)])
    ff = np.array([lugre_force_fast(*a) for a in zip(z, v, level, il, sigma0, s1)])
    fs = np.maximum(level, np.abs(fr))
    assert np.max(np.abs(ff - fr) / fs) < 1e-12
    assert np.max(np.abs(lugre_force_fast_np(z, v, level, il, sigma0, s1) - ff) / fs) < 1e-14


def _block_arrays(rng):
    """Node arrays of three blocks (the last partial) for the staged sweeps: no contact
    over the first block and a half, no slip on a few nodes (a = b = 0: v = 0)."""
    M = 1300
    U = rng.normal(0.0, 1e-3, M + 3)
    v = rng.normal(0.0, 0.05, M + 1)
    k = rng.uniform(1e6, 1e7, M + 1)
    k[M] = 0.0
    a = rng.uniform(0.9, 1.0, M + 1)
    b = rng.uniform(1e-7, 1e-5, M + 1)
    g = rng.normal(0.0, 100.0, M + 1)
    nl = rng.uniform(50.0, 500.0, M + 1)
    nl[1:800] = 0.0
    a[1000:1010] = b[1000:1010] = v[1000:1010] = 0.0
    return M, U, U.copy(), v, k, a, b, g, nl


def _node_forces(M, U, k, g):
    """(slice of nodes 1..M, their displacements, their spring + body forces)."""
    sl = slice(1, M + 1)
    uc = U[2 : M + 2]
    return sl, uc, k[sl] * (U[3 : M + 3] - uc) - k[0:M] * (uc - U[1 : M + 1]) + g[sl]


@pytest.mark.parametrize("alpha", [0.5, 0.941, 1.0, 2.0])
def test_staged_dahl_sweep_equals_the_node_arrays_form(rng, alpha):
    # the blocked, range-limited sweep against the same step on whole node arrays:
    # three blocks (the last partial), no contact over the first block and a half,
    # no slip on a few nodes (a = b = 0: v = 0)
    M, U, Un, v, k, a, b, g, nl = _block_arrays(rng)
    mu = np.full(M + 1, 0.22)
    s0n = 2e4 / 0.22 * np.ones(M + 1)
    fs = mu * nl * rng.uniform(-1.2, 1.2, M + 1)
    dt = 1.25e-4
    sl, uc, force = _node_forces(M, U, k, g)
    lev = mu[sl] * nl[sl]
    vn = a[sl] * v[sl] + b[sl] * (force - fs[sl])
    if alpha == 1.0:
        want_fs = dahl1_step_fast_np(fs[sl], lev, dt * vn, s0n[sl])
    else:
        want_fs = dahl_step_fast_np(fs[sl], lev, dt * vn, s0n[sl], alpha)
    want_dv = b[sl] * fs[sl]
    want_un = uc + dt * vn
    dv = mu.copy()  # the levels, as _mu_into leaves them
    _sweep_dahl_staged(M, U, Un, v, fs, dv, k, a, b, g, nl, s0n, dt, alpha)
    scale = np.maximum(lev, np.abs(want_fs))
    assert np.max(np.abs(fs[sl] - want_fs) / np.maximum(scale, 1e-300)) < 1e-12
    assert np.array_equal(fs[1:800], want_fs[:799])  # no contact: the force kept
    assert np.max(np.abs(v[sl] - vn)) <= 1e-15 * np.max(np.abs(vn))
    assert np.max(np.abs(dv[sl] - want_dv)) <= 1e-15 * np.max(np.abs(want_dv))
    assert np.max(np.abs(Un[2 : M + 2] - want_un)) <= 1e-15 * np.max(np.abs(want_un))


def test_staged_lugre_sweep_equals_the_node_arrays_form(rng):
    # as the Dahl test: three blocks, no contact over the first one and a half, no slip
    # on a few nodes; the bristle z = F/σ0 scale
    M, U, Un, v, k, a, b, g, nl = _block_arrays(rng)
    mu = rng.uniform(0.2, 0.3, M + 1)
    s0n = 10.0 ** rng.uniform(4.0, 6.0, M + 1)
    s1n = 10.0 ** rng.uniform(-2.0, 1.0, M + 1)
    fs = mu * nl * rng.uniform(-1.2, 1.2, M + 1) / s0n
    dt = 1.25e-4
    sl, uc, force = _node_forces(M, U, k, g)
    lev = mu[sl] * nl[sl]
    with np.errstate(divide="ignore"):
        il = 1.0 / lev
    f = lugre_force_fast_np(fs[sl], v[sl], lev, il, s0n[sl], s1n[sl])
    vn = a[sl] * v[sl] + b[sl] * (force - f)
    want_z = lugre_step_fast_np(fs[sl], lev, il, dt * vn, s0n[sl])
    want_dv = b[sl] * f
    want_un = uc + dt * vn
    dv = mu.copy()
    _sweep_lugre_staged(M, U, Un, v, fs, dv, k, a, b, g, nl, s0n, s1n, dt)
    zs = np.maximum(lev / s0n[sl], np.abs(want_z))
    assert np.max(np.abs(fs[sl] - want_z) / np.maximum(zs, 1e-300)) < 1e-12
    assert np.array_equal(fs[1:800], want_z[:799])  # no contact: the bristle kept
    assert np.max(np.abs(v[sl] - vn)) <= 1e-15 * np.max(np.abs(vn))
    assert np.max(np.abs(dv[sl] - want_dv)) <= 1e-14 * np.max(np.abs(want_dv))
    assert np.max(np.abs(Un[2 : M + 2] - want_un)) <= 1e-15 * np.max(np.abs(want_un))
