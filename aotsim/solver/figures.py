"""Figures of one run (:class:`~aotsim.solver.wob.SimResult`), drawn on a given Axes.

``SimResult.plot(ax, kind)`` in a notebook and ``aotsim run --plots DIR``
(:func:`save_plots`) draw with the same functions.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

__all__ = ["KINDS", "draw", "save_plots"]

#: what :func:`draw` can show
KINDS = ("tension", "friction", "velocity", "hook_load", "wob")


def draw(res: Any, ax: Any, kind: str = "friction") -> Any:
    """One panel of a run on ``ax``; returns it.

    ``tension``: axial force before and with the excitation [kN] against arc length;
    ``friction``: wall friction per length [N/m] before and mean with the excitation;
    ``velocity``: the node velocity's range over the averaging window [mm/s];
    ``hook_load`` / ``wob``: the recorded signal [kN] against time, the window shaded.
    """
    if kind == "tension":
        ax.plot(res.s_link, res.tension_pre / 1e3, label="before excitation")
        ax.plot(res.s_link, res.tension_avg / 1e3, label="mean with excitation")
        ax.set_ylabel("axial force [kN]")
    elif kind == "friction":
        ax.plot(res.s, res.friction_pre / res.node_length, label="before")
        ax.plot(res.s, res.friction_avg / res.node_length, label="mean with excitation")
        ax.set_ylabel("wall friction [N/m]")
    elif kind == "velocity":
        ax.fill_between(
            res.s, res.v_min * 1e3, res.v_max * 1e3, alpha=0.5, label="min..max over the window"
        )
        ax.set_ylabel("axial velocity [mm/s]")
    elif kind in ("hook_load", "wob"):
        ax.plot(res.t, res.signals[kind] / 1e3)
        ax.axvspan(*res.window, color="0.9", label="averaging window")
        ax.set_ylabel(f"{'hook load' if kind == 'hook_load' else 'WOB'} [kN]")
        ax.set_xlabel("t [s]")
        return ax
    else:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    ax.set_xlabel("arc length from hook s [m]")
    ax.legend()
    return ax


def save_plots(res: Any, directory: str | Path) -> list[Path]:
    """``profiles.png`` (tension, friction), ``velocity_envelope.png``, ``histories.png``."""
    from matplotlib.figure import Figure

    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    out = []
    fig = Figure(figsize=(8, 7))
    a0, a1 = fig.subplots(2, 1, sharex=True)
    draw(res, a0, "tension")
    draw(res, a1, "friction")
    a0.set_xlabel("")
    fig.suptitle(
        f"ΔWOB = {res.delta_wob / 1e3:.2f} kN ({res.index}), vibration length "
        f"{res.vibration_length:.0f} m"
    )
    fig.tight_layout()
    out.append(d / "profiles.png")
    fig.savefig(out[-1], dpi=110)
    fig = Figure(figsize=(8, 4))
    draw(res, fig.add_subplot(), "velocity")
    fig.tight_layout()
    out.append(d / "velocity_envelope.png")
    fig.savefig(out[-1], dpi=110)
    fig = Figure(figsize=(8, 6))
    a0, a1 = fig.subplots(2, 1, sharex=True)
    draw(res, a0, "hook_load")
    draw(res, a1, "wob")
    a0.set_xlabel("")
    fig.tight_layout()
    out.append(d / "histories.png")
    fig.savefig(out[-1], dpi=110)
    return out
