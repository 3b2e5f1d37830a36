"""Buckling check: where the axial compression exceeds the sinusoidal or helical load.

Critical loads per link (straight-hole formulas, with the link's inclination θ,
bending stiffness E·I, buoyant weight q and radial clearance r = (D_hole − OD)/2
of the pipe body; tool joints narrow the clearance and raise the loads, so the
body's r is the conservative choice):

* inclined (Dawson–Paslay): F_sin = 2·√(E·I·q·sin θ / r); helical (Chen, Lin
  and Cheatham) F_hel = √2·F_sin;
* near vertical, where sin θ → 0 makes those vanish: Lubinski's
  F_sin = 1.94·(E·I·q²)^(1/3) and Wu–Juvkam-Wold's F_hel = 5.55·(E·I·q²)^(1/3);
  the larger of the two forms is used.

Curvature of a build (which raises the loads, He and Kyllingstad) is not
taken into account: conservative in the build. Compression C = −T is checked
in three states: the steady state before the excitation, the mean with the
excitation, and a peak estimate from the vibration, T_avg − Z·V (a travelling
wave carries T = ∓Z·v; V the half range of the link's velocity over the
window, Z = √(EA·ρA)). A warning names the span of arc length and the largest
ratio C/F.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["critical_loads", "buckling_check"]


def critical_loads(ch: Any) -> tuple[np.ndarray, np.ndarray]:
    """Sinusoidal and helical buckling loads per link [N] (see the module docstring)."""
    inc = 0.5 * (ch.inc[1:] + ch.inc[:-1])
    ei, q, r = ch.ei, np.abs(ch.q_link), np.maximum(ch.clearance, 1e-6)
    dp = 2.0 * np.sqrt(ei * q * np.abs(np.sin(inc)) / r)
    vert = np.cbrt(ei * q**2)
    return np.maximum(dp, 1.94 * vert), np.maximum(np.sqrt(2.0) * dp, 5.55 * vert)


def _spans(s: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    out, start = [], None
    for k, m in enumerate(mask):
        if m and start is None:
            start = k
        if start is not None and (not m or k == mask.size - 1):
            end = k if m else k - 1
            out.append((float(s[start]), float(s[end])))
            start = None
    return out


def buckling_check(
    ch: Any, t_pre: np.ndarray, t_avg: np.ndarray, vmin: np.ndarray, vmax: np.ndarray
) -> dict[str, Any]:
    """Where compression exceeds the buckling loads, before, on average and at peaks."""
    f_sin, f_hel = critical_loads(ch)
    s_link = 0.5 * (ch.s[1:] + ch.s[:-1])
    amp = 0.5 * (np.asarray(vmax) - np.asarray(vmin))
    amp = np.where(np.isfinite(amp), amp, 0.0)
    v_link = np.maximum(amp[1:], amp[:-1])
    states = {
        "before": -np.asarray(t_pre),
        "mean": -np.asarray(t_avg),
        "peak": -(np.asarray(t_avg) - ch.impedance * v_link),
    }
    out: dict[str, Any] = {"notes": []}
    what = {"before": "tool off", "mean": "tool on, mean", "peak": "tool on, peak"}
    for name, comp in states.items():
        row, said = {}, []
        for kind, f, who in (
            ("sinusoidal", f_sin, "Dawson–Paslay"),
            ("helical", f_hel, "Chen–Cheatham"),
        ):
            ratio = comp / f
            over = ratio > 1.0
            row[kind] = {"max_ratio": float(np.max(ratio)), "spans_m": _spans(s_link, over)}
            if over.any():
                spans = ", ".join(f"{a:.0f}–{b:.0f}" for a, b in row[kind]["spans_m"][:3])
                said.append(
                    f"the {kind} load ({who}) over s = {spans} m "
                    f"(up to {row[kind]['max_ratio']:.2f}×)"
                )
        if said:
            out["notes"].append(
                f"buckling ({what[name]}): the axial compression exceeds " + " and ".join(said)
            )
        out[name] = row
    return out
