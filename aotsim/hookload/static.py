"""Static soft-string hook load (Johancsik torque & drag, axial part only).

The string is a cable lying on the low or high side of the hole. With tension
T (positive in tension), buoyant weight q [N/m], inclination θ and azimuth φ
along s (0 at the hook, increasing to the bit), axial equilibrium of an element
sliding in the hole is

.. math:: \\frac{dT}{ds} = -q \\cos θ - f, \\qquad f = \\pm μ\\, N,

with ``f`` the wall friction per length acting on the string along +s:
``+μN`` when the string moves up (tripping out, friction adds to the hook
load), ``−μN`` when it moves down (tripping in, and drilling, where in
addition T = −WOB at the bit). Tripping starts from T = 0 at the bit. The
hook load is T(0).

Normal force per length ``N`` (see :func:`contact_force`):

* ``"soft_string"`` – the cable's vector balance
  :math:`N = |T\\, dt/ds + q\\,(e_z - (e_z\\cdot t) t)|`, i.e.
  :math:`N = \\sqrt{(T φ' \\sin θ)^2 + (T θ' - q \\sin θ)^2}` with θ' = dθ/ds
  taken downhole. In a build (θ' > 0) tension pulls the pipe against the high
  side and gravity against the low side, so they partly cancel;
* ``"johancsik"`` – the same with ``+ q sin θ``, the form
  :math:`\\sqrt{(TΔφ\\sin\\bar θ)^2 + (TΔθ + W\\sin\\bar θ)^2}` evaluated with
  Δθ = θ(lower) − θ(upper), as welleng's ``TorqueDrag`` does (it equals
  ``"soft_string"`` in holds and drops-with-compression, and overstates N in
  builds under tension);
* ``"study"`` – :math:`N = q \\sin θ` (gravity only).

Discretisation: elements between the nodes of ``Well.nodes(numerics.ds)``,
split at survey stations and section boundaries;
per element the mean inclination, Δθ/Δs and wrapped Δφ/Δs, and ``q`` as the
element's length-weighted mean (exact across section boundaries); integrated from the
bit up with one predictor–corrector step (N evaluated at the element's mid tension),
second order in Δs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from os import PathLike
from typing import Any, Iterable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aotsim.case import CONTACT_MODELS, Case
from aotsim.errors import CaseError
from aotsim.units import ColumnSpec, read_csv_table

__all__ = [
    "contact_force",
    "StaticProfile",
    "static_profile",
    "hookload_vs_depth",
    "compare_measured",
    "read_measured",
    "error_stats",
    "canonical_mode",
    "HOOKLOAD_MODES",
    "FIELD_NAME",
]

FloatArray = NDArray[np.float64]
#: hook-load modes: the direction of sliding (+1 pulling out, −1 running in, 0 rotating)
_SIGN = {"trip_out": 1.0, "trip_in": -1.0, "drilling": -1.0, "rotating": 0.0}
HOOKLOAD_MODES: tuple[str, ...] = ("trip_in", "trip_out", "drilling", "rotating")
#: the words of a rig's trip sheet for the modes (any case, '-', '_' or ' ' alike)
FIELD_WORDS: dict[str, str] = {
    "pick-up": "trip_out",
    "pickup": "trip_out",
    "pu": "trip_out",
    "trip-out": "trip_out",
    "pooh": "trip_out",
    "slack-off": "trip_in",
    "slackoff": "trip_in",
    "so": "trip_in",
    "trip-in": "trip_in",
    "rih": "trip_in",
    "rotating": "rotating",
    "rotate": "rotating",
    "rot": "rotating",
    "rotating-off-bottom": "rotating",
    "rob": "rotating",
    "drilling": "drilling",
    "sliding": "drilling",
}
#: the field word of each mode, for reports
FIELD_NAME = {
    "trip_out": "pick-up",
    "trip_in": "slack-off",
    "rotating": "rotating",
    "drilling": "drilling",
}


def canonical_mode(word: str) -> str | None:
    """The mode of a trip-sheet word (``pick-up`` → ``trip_out``), or None if unknown."""
    key = "-".join(str(word).strip().lower().replace("_", " ").replace("-", " ").split())
    if key.replace("-", "_") in HOOKLOAD_MODES:
        return key.replace("-", "_")
    return FIELD_WORDS.get(key)


def contact_force(
    tension: ArrayLike,
    q: ArrayLike,
    inc: ArrayLike,
    dinc_ds: ArrayLike,
    dazi_ds: ArrayLike,
    model: str = "soft_string",
) -> Any:
    """Normal (wall contact) force per length N [N/m].

    Parameters
    ----------
    tension : array_like
        Axial force T [N], positive in tension.
    q : array_like
        Buoyant weight per length [N/m].
    inc : array_like
        Inclination θ [rad].
    dinc_ds, dazi_ds : array_like
        dθ/ds and dφ/ds [rad/m], s increasing towards the bit.
    model : {"soft_string", "johancsik", "study"}
        ``soft_string``: √((Tφ' sinθ)² + (Tθ' − q sinθ)²);
        ``johancsik``: √((Tφ' sinθ)² + (Tθ' + q sinθ)²) (welleng's sign);
        ``study``: q sinθ.

    Returns
    -------
    numpy.ndarray or float
        N ≥ 0 [N/m], broadcast over the inputs.
    """
    t, w = np.asarray(tension, dtype=float), np.asarray(q, dtype=float)
    sin_inc = np.sin(np.asarray(inc, dtype=float))
    if model == "study":
        return np.abs(w * sin_inc)
    if model not in CONTACT_MODELS:
        raise ValueError(f"contact model must be one of {CONTACT_MODELS}, got {model!r}")
    sign = -1.0 if model == "soft_string" else 1.0
    lateral = t * np.asarray(dazi_ds, dtype=float) * sin_inc
    vertical = t * np.asarray(dinc_ds, dtype=float) + sign * w * sin_inc
    return np.hypot(lateral, vertical)


@dataclass(frozen=True, eq=False)
class StaticProfile:
    """Steady sliding axial-force profile.

    Attributes
    ----------
    s : numpy.ndarray
        Node arc lengths [m], 0 at the hook, ``s[-1]`` the bit depth.
    tension : numpy.ndarray
        Axial force T [N] (tension positive).
    normal_force : numpy.ndarray
        Contact force per length N [N/m] at the nodes.
    friction : numpy.ndarray
        Wall friction per length on the string along +s [N/m] (±μN).
    q : numpy.ndarray
        Buoyant weight per length [N/m].
    mode : str
        "trip_in", "trip_out" or "drilling".
    mu : float
        Friction coefficient used.
    contact : str
        Contact model used.
    """

    s: FloatArray
    tension: FloatArray
    normal_force: FloatArray
    friction: FloatArray
    q: FloatArray
    mode: str
    mu: float
    contact: str

    @property
    def hookload(self) -> float:
        """Tension at the hook T(0) [N]."""
        return float(self.tension[0])

    @property
    def bit_force(self) -> float:
        """Axial force at the bit [N] (−WOB when drilling)."""
        return float(self.tension[-1])

    @property
    def depth(self) -> float:
        """Bit depth [m]."""
        return float(self.s[-1])

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (lists for arrays), SI units."""
        out: dict[str, Any] = {
            k: getattr(self, k).tolist() for k in ("s", "tension", "normal_force", "friction", "q")
        }
        out.update(mode=self.mode, mu=self.mu, contact=self.contact, hookload=self.hookload)
        return out

    def to_pandas(self):
        """One row per node: ``s [m]``, ``tension [N]``, ``normal_force [N/m]`` …"""
        import pandas as pd

        cols = {"s [m]": self.s, "tension [N]": self.tension}
        cols |= {"normal_force [N/m]": self.normal_force, "friction [N/m]": self.friction}
        return pd.DataFrame(cols | {"q [N/m]": self.q})

    def plot(self, ax: Any = None, kind: str = "tension") -> Any:
        """The profile along the string (:func:`aotsim.hookload.figures.draw_profile`)."""
        from aotsim.hookload.figures import draw_profile

        if ax is None:
            import matplotlib.pyplot as plt

            ax = plt.figure(figsize=(7, 4)).add_subplot()
        return draw_profile(self, ax, kind)

    def _repr_html_(self) -> str:
        from aotfit.htmlout import html_table

        rows = [("hook load", f"{self.hookload / 1e3:.1f} kN"),
                ("force at the bit", f"{self.bit_force / 1e3:.1f} kN"),
                ("bit depth", f"{self.depth:.0f} m"), ("mode", self.mode),
                ("μ", f"{self.mu:g}"), ("contact", self.contact)]  # fmt: skip
        return html_table(["", "value"], rows, "static hook load")

    def __repr__(self) -> str:
        return (
            f"StaticProfile({self.mode}: hook load {self.hookload / 1e3:.1f} kN at "
            f"{self.depth:.0f} m, μ {self.mu:g}, {self.contact})"
        )


def _check_mode(mode: str) -> None:
    if mode not in HOOKLOAD_MODES:
        raise ValueError(f"mode must be one of {HOOKLOAD_MODES}, got {mode!r}")


def static_profile(
    case: Case,
    mode: str,
    mu: float | None = None,
    depth: float | None = None,
    *,
    wob: float | None = None,
    contact: str | None = None,
) -> StaticProfile:
    """Soft-string tension profile with the bit at ``depth``.

    Parameters
    ----------
    case : Case
        Well, string (from the bit up, top section filling to the hook) and fluid.
    mode : {"trip_in", "trip_out", "drilling", "rotating"}
        Direction of sliding; drilling = tripping in with T_bit = −WOB;
        rotating = off bottom, rotating, no axial friction.
    mu : float, optional
        Coulomb friction coefficient; default ``case.friction.mu``.
    depth : float, optional
        Bit depth [m] (string length); default the well's total depth.
    wob : float, optional
        Weight on bit [N] for ``"drilling"``; default ``case.operation.wob``.
    contact : str, optional
        Contact model; default ``case.friction.contact``.

    Returns
    -------
    StaticProfile
    """
    _check_mode(mode)
    mu_v = case.friction.mu if mu is None else float(mu)
    model = case.friction.contact if contact is None else contact
    if model not in CONTACT_MODELS:
        raise ValueError(f"contact model must be one of {CONTACT_MODELS}, got {model!r}")
    from aotsim.hookload.trip import elements

    wn, sn = case.node_grid(depth)
    # Integrate on the nodes plus every survey station and section boundary, so
    # that no element straddles a change of curvature or of q.
    el = elements(case, depth)
    sign = _SIGN[mode]
    t_bit = -(case.operation.wob if wob is None else float(wob)) if mode == "drilling" else 0.0

    tension = np.empty_like(el.s)
    tension[-1] = t_bit
    k_sign = -1.0 if model == "soft_string" else 1.0
    study = model == "study"
    t = t_bit
    for j in range(el.s.size - 2, -1, -1):  # element j spans nodes j (upper) .. j+1 (lower)
        w, sn_j, h = el.q[j], el.sin[j], el.h[j]
        gravity = w * el.cos[j] * h
        if study:
            t = t + gravity + sign * mu_v * abs(w * sn_j) * h
        else:
            lat, bend, wt = el.lat[j], el.bend[j], k_sign * w * sn_j
            n0 = math.hypot(t * lat, t * bend + wt)
            t_mid = t + 0.5 * (gravity + sign * mu_v * n0 * h)
            t = t + gravity + sign * mu_v * math.hypot(t_mid * lat, t_mid * bend + wt) * h
        tension[j] = t
    tension = tension[el.on_node]
    normal = contact_force(tension, sn.q, wn.inc, wn.dinc_ds, wn.dazi_ds, model)
    return StaticProfile(
        s=wn.s.copy(),
        tension=tension,
        normal_force=np.asarray(normal),
        friction=sign * mu_v * np.asarray(normal),
        q=sn.q.copy(),
        mode=mode,
        mu=mu_v,
        contact=model,
    )


def hookload_vs_depth(
    case: Case,
    depths: ArrayLike,
    modes: Iterable[str] = ("trip_in", "trip_out", "drilling"),
    mu: float | None = None,
    contact: str | None = None,
    block_weight: float = 0.0,
) -> Any:
    """Hook load [N] with the bit at each depth (string of that length, top pipe filling up).

    Returns
    -------
    HookLoadCurves
        A mapping ``{"depth": depths, mode: hook loads, ...}`` for every requested mode,
        that also shows itself in a notebook (:mod:`aotsim.hookload.curves`).
    """
    from aotsim.hookload.curves import HookLoadCurves

    d = np.atleast_1d(np.asarray(depths, dtype=float))
    modes = tuple(modes)
    loads: dict[str, FloatArray] = {}
    for m in modes:
        _check_mode(m)
        loads[m] = block_weight + np.array(
            [static_profile(case, m, mu, x, contact=contact).hookload for x in d]
        )
    fr = case.friction
    return HookLoadCurves(
        d, loads, mu=fr.mu if mu is None else mu, contact=contact or fr.contact,
        block_weight=block_weight,
    )  # fmt: skip


def read_measured(
    case: Case, csv_path: str | PathLike[str], default_mode: str | None = None
) -> dict[str, Any]:
    """A trip sheet: ``depth`` [m], ``hookload`` [N], ``mode`` per point, optional ``speed``.

    Columns ``depth`` (bit depth, default m), ``hookload`` (default kN),
    ``mode`` and ``speed`` (trip speed, default m/min), units in brackets. The
    mode takes the trip sheet's words (``pick-up``, ``slack-off``, ``rotating``,
    ``drilling``; or ``trip_out`` / ``trip_in``). A file without a ``mode``
    column, or a blank mode, needs ``default_mode``; there is no silent default.

    Raises
    ------
    CaseError
        Bad file, unknown or missing mode, non-positive hook load or a depth
        beyond the well (naming the file and line).
    """
    cols = (
        ColumnSpec("depth", "m", "m", aliases=("md", "bit_depth")),
        ColumnSpec("hookload", "N", "kN", aliases=("hook_load", "hkld")),
        ColumnSpec("mode", None, required=False),
        ColumnSpec("speed", "m/s", "m/min", required=False, aliases=("trip_speed",)),
    )
    data, lines = read_csv_table(csv_path, cols)
    depth, measured = data["depth"], data["hookload"]
    if depth.size == 0:
        raise CaseError("no data rows", file=csv_path)
    fallback = None
    if default_mode is not None:
        fallback = canonical_mode(default_mode)
        if fallback is None:
            raise CaseError(
                f"unknown mode {default_mode!r}; use pick-up, slack-off, rotating or drilling",
                key="--mode",
            )
    if "mode" not in data and fallback is None:
        raise CaseError(
            "no mode column: say which way the string moved at each point (a 'mode' column "
            "with pick-up, slack-off, rotating or drilling), or give --mode for all points",
            key="mode",
            file=csv_path,
        )
    words = [str(m).strip() for m in data.get("mode", [""] * depth.size)]
    modes = []
    for k, line in enumerate(lines):
        if not words[k]:
            if fallback is None:
                raise CaseError(
                    "blank mode and no --mode default", key="mode", file=csv_path, line=int(line)
                )
            modes.append(fallback)
        else:
            m = canonical_mode(words[k])
            if m is None:
                raise CaseError(
                    "mode must be pick-up, slack-off, rotating or drilling (or trip_out, "
                    f"trip_in), got {words[k]!r}",
                    key="mode",
                    file=csv_path,
                    line=int(line),
                )
            modes.append(m)
        if not 0 < depth[k] <= case.well.total_depth:
            raise CaseError(
                f"depth must be in (0, {case.well.total_depth:g}] m",
                key="depth",
                file=csv_path,
                line=int(line),
            )
        if not measured[k] > 0:
            raise CaseError("hookload must be > 0", key="hookload", file=csv_path, line=int(line))
    speed = np.asarray(data["speed"], float) if "speed" in data else None
    return {"depth": depth, "measured": measured, "mode": modes, "speed": speed, "lines": lines}


def error_stats(model: np.ndarray, measured: np.ndarray) -> dict[str, Any]:
    """Signed errors 100·(model − measured)/measured and their mean |·|, max |·| and bias."""
    err = 100.0 * (np.asarray(model) - np.asarray(measured)) / np.asarray(measured)
    if err.size == 0:
        return {"error_pct": err, "mean_error_pct": None, "max_error_pct": None, "bias_pct": None}
    return {
        "error_pct": err,
        "mean_error_pct": float(np.mean(np.abs(err))),
        "max_error_pct": float(np.max(np.abs(err))),
        "bias_pct": float(np.mean(err)),
    }


def compare_measured(
    case: Case,
    csv_path: str | PathLike[str],
    mu: float | None = None,
    contact: str | None = None,
    *,
    default_mode: str | None = None,
    block_weight: float = 0.0,
) -> dict[str, Any]:
    """Compare field hook loads with the model, as in a field-data validation.

    The trip sheet is read by :func:`read_measured` (a ``mode`` per point, or
    ``default_mode`` for all). ``block_weight`` [N] is added to every model hook
    load (a reading that includes the travelling block and top drive).

    Returns
    -------
    dict
        ``depth`` [m], ``mode``, ``measured`` and ``model`` [N], signed
        ``error_pct`` = 100·(model − measured)/measured, ``mean_error_pct``
        (mean |error|), ``max_error_pct``, ``bias_pct`` (mean signed error),
        ``by_mode`` (the same per mode), ``n``, ``mu``, ``contact``,
        ``block_weight_N`` (and the old names ``max_abs_error_pct``,
        ``mean_abs_error_pct``).
    """
    m = read_measured(case, csv_path, default_mode)
    depth, measured, modes = m["depth"], m["measured"], m["mode"]
    cache: dict[tuple[float, str], float] = {}
    model = np.empty_like(measured)
    for k in range(depth.size):
        key = (float(depth[k]), modes[k])
        if key not in cache:
            cache[key] = static_profile(case, modes[k], mu, key[0], contact=contact).hookload
        model[k] = cache[key] + block_weight
    stats = error_stats(model, measured)
    by_mode = {}
    for mode in dict.fromkeys(modes):
        sel = np.array([x == mode for x in modes])
        st = error_stats(model[sel], measured[sel])
        by_mode[FIELD_NAME[mode]] = {k: v for k, v in st.items() if k != "error_pct"} | {
            "n": int(sel.sum())
        }
    return {
        "depth": depth,
        "mode": modes,
        "measured": measured,
        "model": model,
        **stats,
        "max_abs_error_pct": stats["max_error_pct"],
        "mean_abs_error_pct": stats["mean_error_pct"],
        "by_mode": by_mode,
        "n": int(depth.size),
        "mu": case.friction.mu if mu is None else float(mu),
        "contact": case.friction.contact if contact is None else contact,
        "block_weight_N": float(block_weight),
        "speed": m["speed"],
    }
