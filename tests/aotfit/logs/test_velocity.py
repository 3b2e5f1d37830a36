"""Velocity from position: noise estimate, window rule, reversals, one-direction tests."""

from __future__ import annotations

import numpy as np
import pytest

from aotfit.errors import LogFormatError
from aotfit.logs import Log, ReadOptions
from aotfit.logs.velocity import estimate_velocity, position_noise, slope_noise


def _shear(rng, noise=25e-6, dt=2e-3, speeds=(2.3e-6, 23e-6, 229e-6), slip=300e-6):
    """A one-direction test: load point at piecewise-constant speeds, white position noise."""
    t, x, v = [], [], []
    t0 = x0 = 0.0
    for s in speeds:
        n = int(round(slip / s / dt))
        tt = t0 + dt * np.arange(1, n + 1)
        t.append(tt)
        x.append(x0 + s * (tt - t0))
        v.append(np.full(n, s))
        t0, x0 = tt[-1], x[-1][-1]
    t, x, v = np.concatenate(t), np.concatenate(x), np.concatenate(v)
    return t, x + rng.normal(0, noise, x.size), v


def test_position_noise_is_estimated_from_the_data(rng):
    t = np.arange(20000) * 1e-3
    x = 1e-3 * np.sin(2 * np.pi * 0.5 * t)
    for sigma in (1e-7, 3e-6):
        assert position_noise(x + rng.normal(0, sigma, t.size)) == pytest.approx(sigma, rel=0.05)


def test_noisy_shear_test_is_one_direction_with_steps_kept(rng):
    """±25 µm noise at 500 Hz: velocity by differences would flip sign at every sample."""
    t, x, v = _shear(rng)
    assert np.mean(np.diff(x) < 0) > 0.3  # what central differences would see
    est = estimate_velocity(t, x)
    assert est.one_direction and est.reversals == 0
    assert est.velocity_steps == 2
    assert est.noise_limited and est.position_noise == pytest.approx(25e-6, rel=0.05)
    assert np.all(est.v >= 0)
    for s in (2.3e-6, 23e-6, 229e-6):  # each stage's median within 5 % of the truth
        assert np.median(est.v[v == s]) == pytest.approx(s, rel=0.05)
    # no smearing across a step: 20 samples into the fast stage the speed is there
    first_fast = int(np.flatnonzero(v == 229e-6)[0])
    assert np.median(est.v[first_fast + 20 : first_fast + 60]) == pytest.approx(229e-6, rel=0.1)


def test_window_follows_the_noise_rule_on_a_reciprocating_log(rng):
    """With reversals, one window: the larger of 5 % of the stroke and the noise rule."""
    t = np.arange(20000) * 1e-3
    x = 2e-3 * np.sin(2 * np.pi * 0.5 * t)
    quiet = estimate_velocity(t, x)
    assert quiet.rule == "strokes" and quiet.window == 51 and quiet.reversals == 20
    noisy = estimate_velocity(t, x + rng.normal(0, 20e-6, t.size))
    assert noisy.rule == "noise" and noisy.reversals == 20
    assert noisy.resolution <= 0.05 * noisy.typical_speed
    assert slope_noise(20e-6, 1e-3, noisy.window - 4) > 0.05 * noisy.typical_speed


def test_reversal_needs_more_than_the_noise(rng):
    """A jump back by 1 σ is noise (with the noise itself, up to ~8 σ); by 30 σ, a reversal
    there and back (two turning points)."""
    t = np.arange(4000) * 0.01
    ramp = 1e-6 * t
    for back, expected in ((1.0, 0), (30.0, 2)):
        x = ramp.copy()
        x[2000:] -= back * 1e-7
        est = estimate_velocity(t, x + rng.normal(0, 1e-7, t.size))
        assert est.reversals == expected, back


def test_one_direction_log_reads_without_unsigned_force(rng):
    t, x, _ = _shear(rng)
    f = 0.5 * 1e5 + rng.normal(0, 50, t.size)  # a magnitude, the load point moving forward
    log = Log.from_arrays(
        "shaker",
        {"time": t, "displacement": x, "friction_force": f, "normal_force": np.full(t.size, 1e5)},
    )
    vel = log.provenance["velocity"]
    assert vel["one_direction"] and vel["reversals"] == 0
    assert np.all(log.friction > 0) and np.all(log.v >= 0)
    assert any("noise sets the velocity resolution" in w for w in log.warnings)
    back = Log.from_arrays(
        "shaker",
        {"time": t, "displacement": -x, "friction_force": f, "normal_force": np.full(t.size, 1e5)},
    )
    assert np.all(back.friction < 0)  # the sign follows the direction of travel


def test_unsigned_force_hint_names_the_reversals():
    t = np.arange(3000) * 1e-3
    x = 1e-3 * np.sin(2 * np.pi * t)
    with pytest.raises(LogFormatError, match=r"moves back 6 times by more than"):
        Log.from_arrays(
            "shaker",
            {"time": t, "displacement": x, "friction_force": np.full(t.size, 3.0)},
            meta={"normal_load": 10.0},
        )


@pytest.mark.parametrize("window, samples", [("31", 31), (31, 31), ("40 ms", 41), ("0.02 s", 21)])
def test_velocity_window_option(window, samples):
    t = np.arange(3000) * 1e-3
    x = 1e-3 * np.sin(2 * np.pi * t)
    log = Log.from_arrays(
        "shaker",
        {"time": t, "displacement": x, "friction_force": np.cos(2 * np.pi * t)},
        meta={"normal_load": 10.0},
        options=ReadOptions(velocity_window=window),
    )
    assert log.provenance["velocity"]["window_samples"] == samples
    assert log.provenance["velocity"]["rule"] == "option"


@pytest.mark.parametrize("bad", ["2", "0 s", "-1 ms", "2 N", "soon"])
def test_bad_velocity_window_is_one_line(bad):
    with pytest.raises(LogFormatError, match=r"velocity_window \(--velocity-window\)"):
        ReadOptions(velocity_window=bad)
