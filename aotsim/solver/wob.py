"""ΔWOB index, vibration length and the simulation result.

Averaging rule: the excitation starts at t = 0 from the steady sliding state.
After ``settle_time`` the solver waits for the next period boundary (t = k/f)
and then averages over ``averaging_cycles`` whole periods; with the default
time step a period is an exact number of steps P, so every averaged quantity
is the mean over an integer number of cycles (with a user time step, P =
round(1/(f·Δt)) and the window is whole cycles to within one step).

* f_pre,i  – node i's wall friction [N] in the steady state before the
  excitation (the friction per length times the node length ℓ_i = Δs, or Δs/2
  at the ends and tool faces);
* f_avg,i  – the mean over the window of the friction the scheme applied to
  node i (stick forces included);
* ΔWOB = Σ_i (f_pre,i − f_avg,i) – the nodes are the elements of the study's
  sum Σ (f_pre − f_avg)·Δs;
* vibration length – Σ ℓ_i over the nodes whose mean friction fell by more
  than 1 % (f_avg,i < 0.99·f_pre,i, counted only where f_pre,i > 0).

In force-controlled mode (hook load held, bit on a rock spring) the WOB itself
changes; ``wob_avg − wob_pre`` is the simulated WOB increase to compare with
ΔWOB.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "RECORD_FIELDS",
    "SimResult",
    "build_result",
    "delta_wob",
    "vibration_length",
    "tool_balance_tolerance",
]

#: recorded signals, one column each (state at t_n; velocities at t_n + Δt/2), in
#: the column order the solver's kernel and numpy twin write (aotsim.solver.kernels)
RECORD_FIELDS = (
    "t",
    "hook_load",
    "wob",
    "bit_displacement",
    "bit_velocity",
    "excitation",
    "tool_force_upper",
    "tool_force_lower",
    "tension_above_tool",
    "tension_below_tool",
    "tool_velocity",
    "friction_total",
    "hook_velocity",
)


def tool_balance_tolerance(force_amplitude: float, ds: float) -> float:
    """Allowed misfit [N] of the tool's continuity check (``SimResult.tool_balance_*``).

    The check compares EA·∂U/∂s at a face, extrapolated from the two links on
    its side, with the tool's force; the misfit is the half element's inertia
    against its neighbour's and the friction step of a node: about 2–9 % of
    F_0 at Δs = 0.5–2 m on the verification strings. A wrong excitation
    reading misses by about 2·F_0, a tool mass left out by m·a. Tolerance:
    15 % of max(F_0, 1 kN), times Δs in metres above 1 m.
    """
    return 0.15 * max(abs(force_amplitude), 1e3) * max(1.0, ds)


def delta_wob(f_pre: np.ndarray, f_avg: np.ndarray) -> float:
    """ΔWOB = Σ (f_pre,i − f_avg,i) [N] over node forces."""
    return float(np.sum(np.asarray(f_pre) - np.asarray(f_avg)))


def vibration_length(
    f_pre: np.ndarray, f_avg: np.ndarray, node_length: np.ndarray, drop: float = 0.01
) -> float:
    """String length [m] where the mean friction fell by more than ``drop`` (relative)."""
    f_pre = np.asarray(f_pre)
    live = f_pre > 1e-12 * max(float(np.max(np.abs(f_pre))), 1e-300)
    fell = live & (np.asarray(f_avg) < (1.0 - drop) * f_pre)
    return float(np.sum(np.asarray(node_length)[fell]))


@dataclass(frozen=True, eq=False)
class SimResult:
    """Outcome of one run: indices, profiles (per node / link) and recorded signals.

    Scalars are SI (N, m, s). ``signals`` maps the names of
    :data:`RECORD_FIELDS` (without ``t``) to arrays sampled at
    ``t``; profiles: ``s`` and ``node_length`` per node, ``friction_pre`` /
    ``friction_avg`` [N per node], ``normal`` [N/m], ``v_min``/``v_max``
    [m/s] over the window, ``s_link`` with ``tension_pre``/``tension_avg`` [N].
    """

    delta_wob: float
    vibration_length: float
    hookload_pre: float
    hookload_avg: float
    wob_pre: float
    wob_avg: float
    friction_pre_total: float
    friction_avg_total: float
    t: np.ndarray
    signals: dict[str, np.ndarray]
    s: np.ndarray
    node_length: np.ndarray
    friction_pre: np.ndarray
    friction_avg: np.ndarray
    normal: np.ndarray
    v_min: np.ndarray
    v_max: np.ndarray
    s_link: np.ndarray
    tension_pre: np.ndarray
    tension_avg: np.ndarray
    u_final: np.ndarray
    v_final: np.ndarray
    dt: float
    dt_max: float
    stability_limit: str
    ds: float
    steps: int
    nodes: int
    window: tuple[float, float]
    cycles: int
    elapsed: float
    friction_model: str
    params_source: str
    mode: str
    tool_balance_residual: float
    notes: tuple[str, ...] = field(default=())
    tool_balance_tolerance: float = float("nan")
    settled: bool | None = None
    creep: float = float("nan")
    drift: float = float("nan")
    settle_history: tuple[tuple[float, float, float], ...] = field(default=(), repr=False)
    steady_rule: str = ""
    delta_wob_window: float = float("nan")
    normal_avg: np.ndarray | None = field(default=None, repr=False)
    buckling: dict | None = field(default=None, repr=False)

    @property
    def simulated_time(self) -> float:
        """Simulated time [s]."""
        return self.steps * self.dt

    @property
    def node_updates_per_s(self) -> float:
        """Throughput of the run [node updates per wall-clock second]."""
        return self.nodes * self.steps / self.elapsed if self.elapsed > 0 else float("inf")

    @property
    def wall_speed(self) -> float:
        """Largest sliding speed over the window at nodes with wall friction [m/s]."""
        live = self.friction_pre > 0
        if not np.any(live):
            return 0.0
        return float(np.max(np.maximum(np.abs(self.v_min), np.abs(self.v_max))[live]))

    @property
    def tool_balance_ok(self) -> bool | None:
        """Continuity at the tool held within its tolerance (None: no tool)."""
        if not self.tool_balance_tolerance == self.tool_balance_tolerance:
            return None
        return bool(self.tool_balance_residual <= self.tool_balance_tolerance)

    @property
    def delta_wob_simulated(self) -> float | None:
        """WOB increase simulated directly (force mode), else None [N]."""
        return self.wob_avg - self.wob_pre if self.mode == "force" else None

    def to_dict(self, arrays: bool = False) -> dict[str, Any]:
        """JSON-ready summary (the ``aotsim run --json`` object); ``arrays`` adds profiles."""
        out: dict[str, Any] = {
            "delta_wob_N": self.delta_wob,
            "vibration_length_m": self.vibration_length,
            "hookload_pre_N": self.hookload_pre,
            "hookload_avg_N": self.hookload_avg,
            "wob_N": self.wob_avg,
            "friction_pre_N": self.friction_pre_total,
            "friction_avg_N": self.friction_avg_total,
            "nodes": self.nodes,
            "steps": self.steps,
            "dt_s": self.dt,
            "ds_m": self.ds,
            "simulated_s": self.simulated_time,
            "elapsed_s": self.elapsed,
            "node_updates_per_s": self.node_updates_per_s,
            "friction_model": self.friction_model,
            "params_source": self.params_source,
            "mode": self.mode,
            "delta_wob_simulated_N": self.delta_wob_simulated,
            "settled": self.settled,
            "creep": self.creep,
            "drift_N": self.drift,
            "steady_rule": self.steady_rule,
            "delta_wob_window_N": self.delta_wob_window,
            "window_s": list(self.window),
            "wall_speed_m_s": self.wall_speed,
            "buckling": None
            if self.buckling is None
            else {k: v for k, v in self.buckling.items() if k != "notes"},
            "tool_balance": {
                "residual_N": self.tool_balance_residual,
                "tolerance_N": self.tool_balance_tolerance,
                "ok": self.tool_balance_ok,
            },
            "notes": list(self.notes),
        }
        if arrays:
            for k in (
                "s",
                "node_length",
                "friction_pre",
                "friction_avg",
                "normal",
                "v_min",
                "v_max",
                "s_link",
                "tension_pre",
                "tension_avg",
                "t",
            ):
                out[k] = np.asarray(getattr(self, k)).tolist()
            out["signals"] = {k: v.tolist() for k, v in self.signals.items()}
        return out

    def to_pandas(self):
        """Recorded signals as a :class:`pandas.DataFrame` indexed by time ``t`` [s]."""
        import pandas as pd

        return pd.DataFrame(self.signals, index=pd.Index(self.t, name="t"))

    def plot(self, directory: str | Path) -> list[Path]:
        """Write ``profiles.png``, ``velocity_envelope.png``, ``histories.png``; return paths."""
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        paths = []
        fig, ax = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
        ax[0].plot(self.s_link, self.tension_pre / 1e3, label="before excitation")
        ax[0].plot(self.s_link, self.tension_avg / 1e3, label="mean with excitation")
        ax[0].set_ylabel("axial force [kN]")
        ax[0].legend()
        ax[1].plot(self.s, self.friction_pre / self.node_length, label="before")
        ax[1].plot(self.s, self.friction_avg / self.node_length, label="mean with excitation")
        ax[1].set_ylabel("wall friction [N/m]")
        ax[1].set_xlabel("arc length from hook s [m]")
        ax[1].legend()
        fig.suptitle(
            f"ΔWOB = {self.delta_wob / 1e3:.2f} kN, vibration length {self.vibration_length:.0f} m"
        )
        fig.tight_layout()
        paths.append(d / "profiles.png")
        fig.savefig(paths[-1], dpi=110)
        plt.close(fig)
        fig, ax = plt.subplots(figsize=(8, 4))
        ax.fill_between(
            self.s, self.v_min * 1e3, self.v_max * 1e3, alpha=0.5, label="min..max over the window"
        )
        ax.set_xlabel("arc length from hook s [m]")
        ax.set_ylabel("axial velocity [mm/s]")
        ax.legend()
        fig.tight_layout()
        paths.append(d / "velocity_envelope.png")
        fig.savefig(paths[-1], dpi=110)
        plt.close(fig)
        fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        ax[0].plot(self.t, self.signals["hook_load"] / 1e3)
        ax[0].set_ylabel("hook load [kN]")
        ax[1].plot(self.t, self.signals["wob"] / 1e3)
        ax[1].set_ylabel("WOB [kN]")
        ax[1].set_xlabel("t [s]")
        for a in ax:
            a.axvspan(*self.window, color="0.9")
        fig.tight_layout()
        paths.append(d / "histories.png")
        fig.savefig(paths[-1], dpi=110)
        plt.close(fig)
        return paths


def build_result(pb: Any, state: Any, elapsed: float, backend: str = "numba") -> SimResult:
    """Post-process a finished run (:func:`aotsim.solver.simulate`) into a :class:`SimResult`."""
    ch, st, dr, wf = pb.chain, pb.steady, pb.drive, pb.friction
    nw = state.acc[0]
    if nw <= 0:
        raise ValueError("the run ended before the averaging window")
    f_avg = state.facc / nw
    u_avg = state.uacc / nw
    f_pre = st.friction
    tension_avg = ch.k_right[:-1] * np.diff(u_avg)
    window = getattr(state, "window", None) or pb.window
    n_steps = getattr(state, "n_steps", 0) or pb.n_steps
    rec = state.rec[: (n_steps - 1) // pb.record_every + 1]
    steady = getattr(state, "steady", None) or {}
    notes = list(wf.notes)
    if steady.get("settled") is False:
        notes.append(
            f"not steady by max_settle_time: the bit still creeps at "
            f"{steady['creep']:+.1%} of ROP; ΔWOB may still change by about "
            f"{steady['drift']:.3g} N"
        )
    tol = tool_balance_tolerance(dr.force_amplitude, ch.ds) if ch.tool >= 0 else float("nan")
    if ch.tool >= 0 and not state.acc[3] <= tol:
        notes.append(
            f"tool balance check failed: EA·dU/ds at a tool face differs from the tool's "
            f"force by {state.acc[3]:.4g} N (tolerance {tol:.4g} N)"
        )
    sig = {name: rec[:, k].copy() for k, name in enumerate(RECORD_FIELDS) if name != "t"}
    buck = None
    if getattr(ch, "ei", None) is not None:
        from aotsim.hookload.buckling import buckling_check

        buck = buckling_check(ch, st.tension, tension_avg, state.vmin, state.vmax)
        notes += buck["notes"]
    period = 1.0 / dr.frequency
    s_link = 0.5 * (ch.s[1:] + ch.s[:-1])
    return SimResult(
        delta_wob=delta_wob(f_pre, f_avg),
        vibration_length=vibration_length(f_pre, f_avg, ch.length),
        hookload_pre=float(st.hookload),
        hookload_avg=float(state.acc[1] / nw),
        wob_pre=dr.wob,
        wob_avg=float(state.acc[2] / nw),
        friction_pre_total=float(f_pre.sum()),
        friction_avg_total=float(f_avg.sum()),
        t=rec[:, 0].copy(),
        signals=sig,
        s=ch.s.copy(),
        node_length=ch.length.copy(),
        friction_pre=f_pre.copy(),
        friction_avg=f_avg,
        normal=st.normal.copy(),
        v_min=state.vmin.copy(),
        v_max=state.vmax.copy(),
        s_link=s_link,
        tension_pre=st.tension.copy(),
        tension_avg=tension_avg,
        u_final=state.U[1 : ch.n + 1].copy(),
        v_final=state.v.copy(),
        dt=pb.dt,
        dt_max=pb.dt_max,
        stability_limit=pb.limit,
        ds=ch.ds,
        steps=n_steps,
        nodes=ch.n,
        window=(window[0] * pb.dt, window[1] * pb.dt),
        cycles=int(round((window[1] - window[0]) * pb.dt / period)),
        elapsed=elapsed,
        friction_model=wf.model,
        params_source=wf.source,
        mode=dr.mode,
        tool_balance_residual=float(state.acc[3]),
        tool_balance_tolerance=tol,
        notes=tuple(notes),
        settled=steady.get("settled"),
        creep=float(steady.get("creep", float("nan"))),
        drift=float(steady.get("drift", float("nan"))),
        settle_history=tuple(steady.get("history", ())),
        steady_rule=str(steady.get("rule", "")),
        delta_wob_window=float(steady.get("delta_wob_window", delta_wob(f_pre, f_avg))),
        normal_avg=np.asarray(steady.get("normal_avg", st.normal)).copy(),
        buckling=buck,
    )
