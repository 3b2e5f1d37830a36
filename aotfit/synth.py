"""Synthetic lab logs from any model spec and parameter values: the truth generator.

Three protocols, each returning an :class:`aotfit.logs.Log` (write it with
:func:`write`):

- :func:`tribometer`: linear reciprocating test, velocity-stepped. Within a stage
  the velocity is a smoothed square wave, v(t) = V·g(sin ωt) with
  g(s) = s·√(1+ε²)/√(s²+ε²), so each reversal is a smooth zero crossing lasting
  about ε/π of a stroke pair; ω = π·V/stroke makes each stroke ``stroke`` long.
- :func:`shaker`: relative slip x(t) = v_d·t + A·sin(2πft) (drive + vibration).
- :func:`curve`: per-stage steady friction coefficients.

Noise is Gaussian, seeded, with a standard deviation given as a fraction of the
RMS of the noise-free friction force (``noise=0.005`` is 0.5 % of the level).
The normal force channel gets noise of ``normal_noise`` relative.

``start`` sets the initial state of a dynamic truth (Dahl, LuGre): ``"sliding"``
starts it at the sliding level, as if the test had been running; ``"rest"``
starts it at zero force, as a real rig run does (the specimen was put down, then
moved). Static truths do not care.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from aotfit.logs import Log, format_log
from aotfit.models import Series, parse_spec

#: the tribometer's 13 velocity stages [mm/s]
DEFAULT_STAGES_MM_S = (0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0)


STARTS = ("sliding", "rest")


def _truth(model, params, t, v, normal, steady=False, v_eps=None, n_ref=None, start="sliding"):
    if start not in STARTS:
        raise ValueError(f"start must be one of {STARTS}, got {start!r}")
    model = parse_spec(model)
    series = Series.from_segments(
        [(t, v, normal)],
        steady=steady,
        v_eps=v_eps,
        n_ref=n_ref,
        f_start=[0.0] if start == "rest" else None,
    )
    return model.evaluate(model.vector(dict(params)), series)


def _noisy(rng, clean, noise):
    scale = noise * float(np.sqrt(np.mean(clean**2)))
    return clean + rng.normal(0.0, scale, size=clean.shape) if noise > 0 else clean.copy()


def stage_velocity(speed: float, tau: np.ndarray, stroke: float, reversal: float) -> np.ndarray:
    """Velocity [m/s] of one reciprocating stage at plateau ``speed`` [m/s].

    v(τ) = V·g(sin ωτ), g(s) = s·√(1+ε²)/√(s²+ε²), ω = π·V/stroke (module docstring);
    ``tau`` [s] is the time since the stage started, ``stroke`` [m], ``reversal`` = ε.
    :mod:`aotfit.plan` builds the stages of a proposed test with it.
    """
    s = np.sin(np.pi * speed / stroke * np.asarray(tau, dtype=float))
    return speed * s * np.sqrt(1 + reversal**2) / np.sqrt(s**2 + reversal**2)


def tribometer(
    model: str,
    params: Mapping[str, float],
    *,
    velocities_mm_s: Sequence[float] = DEFAULT_STAGES_MM_S,
    stage_duration: float = 180.0,
    rate: float = 20.0,
    stroke: float | Sequence[float] = 5e-3,
    normal_load: float | Sequence[float] = 40.0,
    reversal: float = 0.1,
    noise: float = 0.005,
    normal_noise: float = 0.001,
    seed: int = 0,
    meta: Mapping[str, object] | None = None,
    include_position: bool = True,
    n_ref: float | None = None,
    start: str = "sliding",
    v_eps: float | None = None,
) -> Log:
    """A velocity-stepped reciprocating tribometer log.

    Parameters
    ----------
    model, params : spec string and parameter values (SI) of the truth.
    velocities_mm_s : stage sliding speeds [mm/s].
    stage_duration : seconds per stage. rate : sampling rate [Hz].
    stroke : stroke length [m]; a sequence gives one per stage.
    normal_load : [N]; a sequence gives one load per stage.
    reversal : ε of the reversal smoothing (fraction of a stroke spent reversing ≈ ε/π).
    noise, normal_noise : relative noise of the friction and normal force channels.
    n_ref : reference load of a ``load_exponent`` truth [N] (default: the log's median
        load). Give the same value to every log of a load series, so that the series
        follows one law; a fit then uses the median over all its logs.
    v_eps : velocity resolution [m/s] that smooths the truth's sign (default: the log's
        own, :func:`aotfit.models.velocity_resolution`). A log whose fast stages make
        its own resolution coarse (1e-4 of its top speed at least) gets a blurred truth
        at its slow stages; give the resolution of the logs it will be fitted with.
    """
    rng = np.random.default_rng(seed)
    n_stage = int(round(stage_duration * rate))
    loads = np.broadcast_to(np.asarray(normal_load, dtype=float), (len(velocities_mm_s),))
    strokes = np.broadcast_to(np.asarray(stroke, dtype=float), (len(velocities_mm_s),))
    ts, vs, ns, st = [], [], [], []
    for i, vmm in enumerate(velocities_mm_s):
        tau = np.arange(n_stage) / rate
        vs.append(stage_velocity(vmm * 1e-3, tau, float(strokes[i]), reversal))
        ts.append(tau + i * stage_duration)
        ns.append(np.full(n_stage, loads[i]))
        st.append(np.full(n_stage, i + 1.0))
    t = np.concatenate(ts)
    v = np.concatenate(vs)
    normal = np.concatenate(ns)
    force = _truth(model, params, t, v, normal, n_ref=n_ref, start=start, v_eps=v_eps)
    columns = {
        "time": t,
        "velocity": v,
        "normal_force": normal * (1 + normal_noise * rng.standard_normal(len(t))),
        "friction_force": _noisy(rng, force, noise),
        "stage": np.concatenate(st),
    }
    if include_position:
        x = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
        columns = {"time": t, "position": x, **{k: c for k, c in columns.items() if k != "time"}}
    md = {"kind": "tribometer", "normal_load": float(np.mean(loads))}
    md.update(meta or {})
    return Log.from_arrays("tribometer", columns, meta=md)


def shaker(
    model: str,
    params: Mapping[str, float],
    *,
    frequency: float = 10.0,
    amplitude: float = 2e-4,
    drive_velocity: float = 0.0,
    duration: float = 3.0,
    rate: float = 2000.0,
    normal_load: float = 40.0,
    noise: float = 0.005,
    normal_noise: float = 0.001,
    seed: int = 0,
    meta: Mapping[str, object] | None = None,
    n_ref: float | None = None,
    start: str = "sliding",
    normal_column: bool = True,
) -> Log:
    """A shaker-rig log: sinusoidal slip of amplitude A [m] at f [Hz] on a drive v_d [m/s].

    ``n_ref`` as for :func:`tribometer`; ``start`` as in the module docstring.
    ``normal_column=False`` writes neither a normal-force column nor a
    ``normal_load`` metadata value (a rig without a load cell, a band-brake
    damper): the friction force and the displacement only.
    """
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration * rate))) / rate
    w = 2 * np.pi * frequency
    x = drive_velocity * t + amplitude * np.sin(w * t)
    v = drive_velocity + amplitude * w * np.cos(w * t)
    normal = np.full_like(t, normal_load)
    force = _truth(model, params, t, v, normal, n_ref=n_ref, start=start)
    columns = {
        "time": t,
        "displacement": x,
        "velocity": v,
        "normal_force": normal * (1 + normal_noise * rng.standard_normal(len(t))),
        "friction_force": _noisy(rng, force, noise),
    }
    md = {
        "kind": "shaker",
        "normal_load": normal_load,
        "frequency": frequency,
        "amplitude": amplitude,
        "drive_velocity": drive_velocity,
    }
    if not normal_column:
        del columns["normal_force"], md["normal_load"]
    md.update(meta or {})
    return Log.from_arrays("shaker", columns, meta=md)


def curve(
    model: str,
    params: Mapping[str, float],
    *,
    velocities_mm_s: Sequence[float] = DEFAULT_STAGES_MM_S,
    both_directions: bool = True,
    noise: float = 0.005,
    n_per_stage: int = 100,
    seed: int = 0,
    meta: Mapping[str, object] | None = None,
) -> Log:
    """Per-stage steady friction coefficients mu(v) with a standard deviation column."""
    rng = np.random.default_rng(seed)
    v = np.asarray(velocities_mm_s, dtype=float) * 1e-3
    if both_directions:
        v = np.concatenate([v, -v])
    t = np.arange(len(v), dtype=float)
    mu = _truth(model, params, t, v, np.ones_like(v), steady=True)
    sem = noise * float(np.sqrt(np.mean(mu**2)))
    columns = {
        "velocity": v,
        "friction_coefficient": mu + rng.normal(0.0, sem, size=mu.shape),
        "friction_coefficient_std": np.full_like(v, sem * np.sqrt(n_per_stage)),
        "n": np.full_like(v, float(n_per_stage)),
    }
    md = {"kind": "curve"}
    md.update(meta or {})
    return Log.from_arrays("curve", columns, meta=md)


def load_sweep(
    *,
    loads_N: tuple[float, float] = (0.01, 3.0),
    n_loads: int = 16,
    repeats: int = 2,
    mu_high: float = 1.2,
    exponent: float = -0.22,
    mu_max: float = 2.8,
    speed_mm_s: float = 1.0,
    noise: float = 0.1,
    seed: int = 0,
    meta: Mapping[str, object] | None = None,
) -> Log:
    """A tribometer load sweep as a curve log: μ against the normal force at one speed.

    μ(N) = min(mu_max, mu_high·(N/N_high)^exponent)·(1 + noise·ε), ε standard normal, at
    ``n_loads`` loads spaced evenly in log N over ``loads_N`` (N_high the largest),
    ``repeats`` rows each. With the defaults, an elastomer on a polymer: μ 1.2 at 3 N,
    rising as N^−0.22 towards light loads, where adhesion holds it at 2.8 (below
    0.064 N); ``noise`` is the relative scatter of one row.
    """
    rng = np.random.default_rng(seed)
    loads = np.repeat(np.geomspace(loads_N[0], loads_N[1], n_loads), repeats)
    mu = np.minimum(mu_max, mu_high * (loads / loads_N[1]) ** exponent)
    columns = {
        "velocity": np.full_like(loads, speed_mm_s * 1e-3),
        "normal_force": loads,
        "friction_coefficient": mu * (1.0 + noise * rng.standard_normal(loads.size)),
    }
    md = {"kind": "curve"}
    md.update(meta or {})
    return Log.from_arrays("curve", columns, meta=md)


def write(log: Log, path: str | Path, **kwargs) -> Path:
    """Write a log as CSV (see :func:`aotfit.logs.format_log` for the options)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(format_log(log, **kwargs), encoding="utf-8")
    return path
