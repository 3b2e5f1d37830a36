"""Figures of the hook-load work on a given matplotlib Axes."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

__all__ = ["draw_hookload", "draw_profile"]


def draw_hookload(curves: Any, ax: Any, measured: Mapping[str, Any] | None = None) -> Any:
    """Hook load [kN] against bit depth [m], one line per mode; measured points on top."""
    for mode in curves.modes:
        ax.plot(curves.depth, np.asarray(curves[mode]) / 1e3, "-", label=mode.replace("_", " "))
    if measured is not None:
        depth = np.asarray(measured["depth"])
        load = np.asarray(measured["measured"])
        ax.plot(depth, load / 1e3, "k.", ms=4, label="measured")
    ax.set_xlabel("bit depth [m]")
    ax.set_ylabel("hook load [kN]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return ax


def draw_profile(profile: Any, ax: Any, kind: str = "tension") -> Any:
    """One static profile along the string: ``tension`` [kN], ``normal_force`` or
    ``friction`` [N/m] against arc length from the hook [m]."""
    if kind == "tension":
        ax.plot(profile.s, profile.tension / 1e3)
        ax.set_ylabel("axial force [kN]")
    elif kind in ("normal_force", "friction"):
        ax.plot(profile.s, getattr(profile, kind))
        ax.set_ylabel(f"{kind.replace('_', ' ')} [N/m]")
    else:
        raise ValueError(f"kind must be 'tension', 'normal_force' or 'friction', got {kind!r}")
    ax.set_xlabel("arc length from the hook s [m]")
    ax.set_title(f"{profile.mode.replace('_', ' ')}, μ {profile.mu:g}, {profile.contact}")
    return ax
