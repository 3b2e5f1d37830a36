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
* vibration zone Z – the nodes whose mean friction fell by more than 1 %
  (f_avg,i < 0.99·f_pre,i, counted only where f_pre,i > 0); the vibration
  length is Σ ℓ_i over Z.

Two readings of the study's sum Σ (f_pre − f_avg)·Δx (``[wob] index``; both are
always computed, ``SimResult.delta_wob`` reports the chosen one):

* ``net`` (default): ΔWOB = Σ_i (f_pre,i − f_avg,i) over all nodes, the signed
  mean friction before minus with the tool. By the string's mean force balance
  (the hook lowered at ROP, mean acceleration zero) this is the mean force the
  wall no longer takes, so it is what the bit feels: the WOB increase at a held
  hook load (``mode = "force"`` simulates it directly);
* ``static_to_dynamic``: ΔWOB_sd = Σ_{i∈Z} (μ(0)·N_i − ⟨|f_i|⟩ − c_v·N_i·⟨|v_i|⟩),
  the static friction of the zone's nodes at rest (μ(0) the law's level at zero
  speed, μ_s or μ_c; N_i the contact force per node before the excitation)
  against the mean magnitude of the friction with the tool (the viscous wall term
  c_v·N·v included: while sliding it points the same way as the dry friction,
  while stuck it is zero). This is the study's "static friction converted into
  dynamic" of a string at rest: it counts how much holding force the vibration
  frees, not the net force that reaches the bit (a node that slides back and forth
  has ⟨f⟩ ≈ 0 but ⟨|f|⟩ ≈ μ_k·N). It scales with μ_s/μ_k − 1 where the net
  relief scales with μ_k.

In force-controlled mode (hook load held, bit on a rock spring) the WOB itself
changes; ``wob_avg − wob_pre`` is the simulated WOB increase to compare with
ΔWOB.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from aotsim.case.settings import WOB_INDICES

__all__ = [
    "INDICES",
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


#: the readings of the ΔWOB index (the module docstring defines them)
INDICES = WOB_INDICES


def delta_wob(f_pre: np.ndarray, f_avg: np.ndarray) -> float:
    """Net ΔWOB = Σ (f_pre,i − f_avg,i) [N] over node forces."""
    return float(np.sum(np.asarray(f_pre) - np.asarray(f_avg)))


def vibration_zone(f_pre: np.ndarray, f_avg: np.ndarray, drop: float = 0.01) -> np.ndarray:
    """Mask of the nodes whose mean friction fell by more than ``drop`` (relative)."""
    f_pre = np.asarray(f_pre)
    live = f_pre > 1e-12 * max(float(np.max(np.abs(f_pre))), 1e-300)
    return live & (np.asarray(f_avg) < (1.0 - drop) * f_pre)


def vibration_length(
    f_pre: np.ndarray, f_avg: np.ndarray, node_length: np.ndarray, drop: float = 0.01
) -> float:
    """String length [m] where the mean friction fell by more than ``drop`` (relative)."""
    return float(np.sum(np.asarray(node_length)[vibration_zone(f_pre, f_avg, drop)]))


def static_to_dynamic(
    f_static: np.ndarray,
    f_pre: np.ndarray,
    f_avg: np.ndarray,
    f_abs_avg: np.ndarray,
    viscous_abs_avg: np.ndarray | float = 0.0,
    drop: float = 0.01,
) -> float:
    """The study's reading ΔWOB_sd = Σ_{i∈Z} (f_static,i − ⟨|f_i|⟩ − ⟨|f_v,i|⟩) [N].

    Parameters
    ----------
    f_static : the static friction of each node at rest, μ(0)·N_i [N]
    f_pre, f_avg : signed mean friction per node before and with the tool [N]
      (they set the zone Z, :func:`vibration_zone`)
    f_abs_avg : mean magnitude of the dry wall friction per node with the tool [N]
    viscous_abs_avg : mean magnitude of the viscous wall term c_v·N_i·⟨|v_i|⟩ [N]
    """
    zone = vibration_zone(f_pre, f_avg, drop)
    rest = np.asarray(f_static) - np.asarray(f_abs_avg) - np.asarray(viscous_abs_avg)
    return float(np.sum(rest[zone]))


@dataclass(frozen=True, eq=False)
class SimResult:
    """Outcome of one run: indices, profiles (per node / link) and recorded signals.

    ``delta_wob`` is the reading ``index`` names (``"net"`` or
    ``"static_to_dynamic"``); ``delta_wob_net`` and ``delta_wob_static_to_dynamic``
    are both readings (the module docstring defines them). Scalars are SI (N, m, s).
    ``signals`` maps the names of :data:`RECORD_FIELDS` (without ``t``) to arrays
    sampled at ``t``; profiles: ``s`` and ``node_length`` per node, ``friction_pre`` /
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
    index: str = "net"
    delta_wob_net: float = float("nan")
    delta_wob_static_to_dynamic: float = float("nan")
    friction_abs_avg: np.ndarray | None = field(default=None, repr=False)
    friction_static: np.ndarray | None = field(default=None, repr=False)

    @property
    def indices(self) -> dict[str, float]:
        """Both readings of ΔWOB [N]: ``{"net_N": …, "static_to_dynamic_N": …}``."""
        return {
            "net_N": self.delta_wob_net,
            "static_to_dynamic_N": self.delta_wob_static_to_dynamic,
        }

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
            "index": self.index,
            "indices": self.indices,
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

    def plot(self, ax: Any = None, kind: str = "friction") -> Any:
        """One panel of the run on ``ax`` (a new figure when None); returns the Axes.

        ``kind``: ``"tension"``, ``"friction"``, ``"velocity"``, ``"hook_load"`` or
        ``"wob"`` (:func:`aotsim.solver.figures.draw`, what ``aotsim run --plots`` draws).
        """
        from aotsim.solver.figures import draw

        if ax is None:
            import matplotlib.pyplot as plt

            ax = plt.figure(figsize=(8, 4)).add_subplot()
        return draw(self, ax, kind)

    def save_plots(self, directory: str | Path) -> list[Path]:
        """Write ``profiles.png``, ``velocity_envelope.png``, ``histories.png``; their paths."""
        from aotsim.solver.figures import save_plots

        return save_plots(self, directory)

    def _repr_html_(self) -> str:
        from aotfit.htmlout import html_table

        rows = [
            ("ΔWOB", f"{self.delta_wob / 1e3:.2f} kN ({self.index})"),
            ("net / static→dynamic", f"{self.delta_wob_net / 1e3:.2f} / "
             f"{self.delta_wob_static_to_dynamic / 1e3:.2f} kN"),
            ("vibration length", f"{self.vibration_length:.0f} m"),
            ("hook load", f"{self.hookload_pre / 1e3:.1f} → {self.hookload_avg / 1e3:.1f} kN"),
            ("wall friction", f"{self.friction_pre_total / 1e3:.1f} → "
             f"{self.friction_avg_total / 1e3:.1f} kN"),
            ("wall speed", f"{self.wall_speed * 1e3:.0f} mm/s"),
            ("friction", f"{self.friction_model} ({self.params_source})"),
            ("run", f"{self.nodes} nodes, {self.simulated_time:.3g} s simulated, window "
             f"{self.window[0]:.2f}–{self.window[1]:.2f} s, settled {self.settled}"),
        ]  # fmt: skip
        return html_table(["", "value"], rows, "aotsim run", self.notes)

    def __repr__(self) -> str:
        return (
            f"SimResult(ΔWOB {self.delta_wob / 1e3:.2f} kN ({self.index}; net "
            f"{self.delta_wob_net / 1e3:.2f}, static→dynamic "
            f"{self.delta_wob_static_to_dynamic / 1e3:.2f} kN), vibration length "
            f"{self.vibration_length:.0f} m, {self.nodes} nodes, {len(self.notes)} notes)"
        )


def build_result(pb: Any, state: Any, elapsed: float, backend: str = "numba") -> SimResult:
    """Post-process a finished run (:func:`aotsim.solver.simulate`) into a :class:`SimResult`."""
    ch, st, dr, wf = pb.chain, pb.steady, pb.drive, pb.friction
    nw = state.acc[0]
    if nw <= 0:
        raise ValueError("the run ended before the averaging window")
    f_avg = state.facc / nw
    f_abs = state.faacc / nw
    u_avg = state.uacc / nw
    f_pre = st.friction
    f_static = wf.static_coefficient * st.normal_node
    viscous_abs = wf.c_v_per_n * st.normal_node * (state.vaacc / nw)
    net = delta_wob(f_pre, f_avg)
    sd = static_to_dynamic(f_static, f_pre, f_avg, f_abs, viscous_abs)
    index = getattr(pb, "index", "net")
    if index not in INDICES:
        raise ValueError(f"index must be one of {INDICES}, got {index!r}")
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
        delta_wob=net if index == "net" else sd,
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
        delta_wob_window=float(steady.get("delta_wob_window", net)),
        normal_avg=np.asarray(steady.get("normal_avg", st.normal)).copy(),
        buckling=buck,
        index=index,
        delta_wob_net=net,
        delta_wob_static_to_dynamic=sd,
        friction_abs_avg=f_abs,
        friction_static=f_static,
    )
