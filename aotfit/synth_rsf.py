"""Synthetic rock-friction logs: a spring-slider under rate-and-state friction.

A load point moves at a piecewise-constant velocity (velocity steps); an elastic rig of
stiffness k [1/m] (friction coefficient per metre of load-point travel) couples it to a
slider whose friction follows the Dieterich (aging) or Ruina (slip) law (equations in
:mod:`aotfit.models.ratestate`). The truth is integrated with :func:`scipy.integrate.solve_ivp`
(Radau, rtol 1e-10), stage by stage so no step straddles a velocity jump: independent of the
Rosenbrock integrator the fits use. The log holds what a rig records: time, the load
point's displacement with position noise, the friction coefficient (or the friction and
normal forces when a normal-stress history is given) with its own noise.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from aotfit.logs import Log


@dataclass(frozen=True)
class SpringSlider:
    """Truth of a synthetic velocity-step test (SI units).

    Attributes
    ----------
    a, b, d_c : rate-and-state parameters [-], [-], [m]
    k : rig stiffness [1/m]
    mu0 : steady friction at v0 [-]
    v0 : reference velocity [m/s] (the first stage's velocity when None)
    law : ``"aging"`` or ``"slip"``
    h_slip : linear slip hardening [1/m]
    """

    a: float
    b: float
    d_c: float
    k: float
    mu0: float = 0.6
    v0: float | None = None
    law: str = "aging"
    h_slip: float = 0.0

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def _rhs(truth: SpringSlider, vlp: float, v0: float):
    c = v0 / truth.d_c

    def f(_t, y):
        lam, psi = y[0], y[1]
        v = v0 * np.exp(lam)
        if truth.law == "aging":
            g = c * (np.exp(-psi) - np.exp(lam))
        else:
            g = -c * np.exp(lam) * (lam + psi)
        dlam = (truth.k * (vlp - v) - truth.h_slip * v - truth.b * g) / truth.a
        return [dlam, g, v]

    return f


def simulate(
    truth: SpringSlider, velocities: Sequence[float], durations: Sequence[float], dt: float
) -> dict[str, np.ndarray]:
    """Noise-free spring-slider response: time, load-point displacement, slip velocity, mu.

    Stage i moves the load point at ``velocities[i]`` [m/s] for ``durations[i]`` [s];
    sampled every ``dt`` [s]. The slider starts at steady state at the first velocity.
    """
    v0 = truth.v0 or float(velocities[0])
    lam0 = np.log(velocities[0] / v0)
    y = np.array([lam0, -lam0, 0.0])
    ts, xs, vs, mus = [], [], [], []
    t0, x0 = 0.0, 0.0
    for k, (vlp, dur) in enumerate(zip(velocities, durations)):
        n = int(round(dur / dt))
        times = t0 + dt * np.arange(0 if k == 0 else 1, n + 1)
        sol = solve_ivp(
            _rhs(truth, float(vlp), v0),
            (t0, t0 + n * dt),
            y,
            method="Radau",
            t_eval=times,
            rtol=1e-10,
            atol=1e-12,
            first_step=min(dt, 1e-6),
        )
        if not sol.success:
            raise RuntimeError(f"spring-slider integration failed: {sol.message}")
        lam, psi, slip = sol.y
        ts.append(times)
        xs.append(x0 + vlp * (times - t0))
        vs.append(v0 * np.exp(lam))
        mus.append(truth.mu0 + truth.a * lam + truth.b * psi + truth.h_slip * slip)
        y = sol.y[:, -1].copy()
        t0, x0 = times[-1], xs[-1][-1]
    return {
        "time": np.concatenate(ts),
        "x_lp": np.concatenate(xs),
        "v_slip": np.concatenate(vs),
        "mu": np.concatenate(mus),
    }


@dataclass(frozen=True)
class VelocityStepTest:
    """A synthetic test: its truth, the log and the noise that made it."""

    truth: SpringSlider
    log: Log
    noise_x: float
    noise_mu: float
    extra: dict = field(default_factory=dict)


def velocity_step_log(
    truth: SpringSlider,
    velocities: Sequence[float] = (1e-6, 1e-5, 1e-6, 1e-5),
    slip_per_step: float = 2e-4,
    dt: float | None = None,
    *,
    noise_x: float = 0.2e-6,
    noise_mu: float = 2e-4,
    noisy_fraction: tuple[float, float] = (0.0, 1.0),
    quiet_noise_x: float | None = None,
    give_stiffness: bool = True,
    seed: int = 0,
    path: str = "<spring-slider>",
) -> VelocityStepTest:
    """A velocity-step log of the spring-slider ``truth`` with realistic noise.

    Parameters
    ----------
    velocities : load-point velocity of each stage [m/s]
    slip_per_step : load-point travel of each stage [m]
    dt : sample step [s]; default: 1/200 of the fastest stage's duration, at most 0.1 s
    noise_x : standard deviation of the displacement noise [m] over the noisy part
    noise_mu : standard deviation of the friction-coefficient noise [-]
    noisy_fraction : the part of the test (start, end as fractions of its duration) over
        which ``noise_x`` applies; elsewhere ``quiet_noise_x`` (default noise_x / 50)
    give_stiffness : write ``stiffness`` into the log's metadata (the coupling "given")
    seed : seed of the noise generator
    """
    rng = np.random.default_rng(seed)
    durations = [slip_per_step / v for v in velocities]
    if dt is None:
        dt = min(0.1, min(durations) / 200.0)
    sim = simulate(truth, velocities, durations, dt)
    t = sim["time"]
    frac = (t - t[0]) / (t[-1] - t[0])
    noisy = (frac >= noisy_fraction[0]) & (frac <= noisy_fraction[1])
    quiet = noise_x / 50.0 if quiet_noise_x is None else quiet_noise_x
    sx = np.where(noisy, noise_x, quiet)
    x = sim["x_lp"] + rng.normal(0.0, 1.0, t.size) * sx
    mu = sim["mu"]
    meta = {"stiffness": truth.k} if give_stiffness else {}
    cols = {
        "time": t,
        "displacement": x,
        "friction_coefficient": mu + rng.normal(0.0, noise_mu, t.size),
    }
    log = Log.from_arrays("shaker", cols, meta=meta, path=path)
    return VelocityStepTest(truth, log, noise_x, noise_mu, {"sim": sim})


def biaxial_log(
    *,
    seed: int = 0,
    velocities: Sequence[float] = (2.3e-6, 23e-6, 229e-6),
    stresses: Sequence[float] = (75e6, 100e6),
    mu_at: Sequence[float] = (0.51, 0.49),
    a: float = 0.006,
    b: float = 0.004,
    d_c: float = 20e-6,
    k: float = 3e3,
    slip_per_step: float = 300e-6,
    dt: float = 2e-3,
    noise_x: float = 25e-6,
    noise_mu: float = 5e-4,
    area: float = 2.5e-3,
    path: str = "<biaxial>",
) -> VelocityStepTest:
    """A noisy double-direct-shear test: the velocity sequence at each normal stress.

    Friction coefficient at the first velocity: ``mu_at`` at ``stresses`` (0.51 at 75 MPa,
    0.49 at 100 MPa). The log holds time, load-point displacement (uniform noise of
    ±``noise_x`` on every sample over the middle 60 % of the test), friction force and
    normal force [N] over ``area`` [m²]; no stiffness, no velocity column.
    """
    rng = np.random.default_rng(seed)
    parts = []
    t_off = x_off = 0.0
    for stress, mu0 in zip(stresses, mu_at):
        truth = SpringSlider(a=a, b=b, d_c=d_c, k=k, mu0=mu0, v0=velocities[0])
        durations = [slip_per_step / v for v in velocities]
        sim = simulate(truth, velocities, durations, dt)
        parts.append((sim["time"] + t_off, sim["x_lp"] + x_off, sim["mu"], stress))
        t_off = parts[-1][0][-1] + dt
        x_off = parts[-1][1][-1] + velocities[0] * dt
    t = np.concatenate([p[0] for p in parts])
    x = np.concatenate([p[1] for p in parts])
    mu = np.concatenate([p[2] for p in parts])
    sn = np.concatenate([np.full(p[0].size, p[3]) for p in parts])
    frac = (t - t[0]) / (t[-1] - t[0])
    noisy = (frac > 0.2) & (frac < 0.8)
    x = x + np.where(noisy, rng.uniform(-noise_x, noise_x, t.size), rng.normal(0, 0.2e-6, t.size))
    normal = sn * area * (1.0 + rng.normal(0, 2e-4, t.size))
    friction = (mu + rng.normal(0, noise_mu, t.size)) * normal
    cols = {"time": t, "displacement": x, "friction_force": friction, "normal_force": normal}
    truth = SpringSlider(a=a, b=b, d_c=d_c, k=k, mu0=mu_at[0], v0=velocities[0])
    beta = 1.0 + np.log(mu_at[1] / mu_at[0]) / np.log(stresses[1] / stresses[0])
    log = Log.from_arrays("shaker", cols, path=path)
    return VelocityStepTest(truth, log, noise_x, noise_mu, {"beta": float(beta)})
