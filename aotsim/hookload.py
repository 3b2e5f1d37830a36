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
from aotsim.string import MODES
from aotsim.units import ColumnSpec, read_csv_table

__all__ = [
    "contact_force",
    "StaticProfile",
    "static_profile",
    "hookload_vs_depth",
    "compare_measured",
]

FloatArray = NDArray[np.float64]
_SIGN = {"trip_out": 1.0, "trip_in": -1.0, "drilling": -1.0}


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


def _check_mode(mode: str) -> None:
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")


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
    mode : {"trip_in", "trip_out", "drilling"}
        Direction of sliding; drilling = tripping in with T_bit = −WOB.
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
    wn, sn = case.node_grid(depth)
    end = float(wn.s[-1])
    # Integrate on the nodes plus every survey station and section boundary, so
    # that no element straddles a change of curvature or of q.
    extra = np.r_[case.well.md, case.string.boundaries(end)]
    s = np.unique(np.r_[wn.s, extra[(extra > 0) & (extra < end)]])
    on_node = np.searchsorted(s, wn.s)
    geo = case.well.at(s)
    inc = geo.inc
    ds = np.diff(s)
    q_el = np.diff(case.string.weight_integral(s, case.fluid.density, end)) / ds
    inc_el = 0.5 * (inc[1:] + inc[:-1])
    dinc_el = np.diff(inc) / ds
    dazi_el = ((np.diff(geo.azi) + np.pi) % (2 * np.pi) - np.pi) / ds
    sign = _SIGN[mode]
    t_bit = -(case.operation.wob if wob is None else float(wob)) if mode == "drilling" else 0.0

    tension = np.empty_like(s)
    tension[-1] = t_bit
    sin_el, cos_el = np.sin(inc_el), np.cos(inc_el)
    k_sign = -1.0 if model == "soft_string" else 1.0
    study = model == "study"
    t = t_bit
    for j in range(s.size - 2, -1, -1):  # element j spans nodes j (upper) .. j+1 (lower)
        w, sn_j, h = q_el[j], sin_el[j], ds[j]
        gravity = w * cos_el[j] * h
        if study:
            t = t + gravity + sign * mu_v * abs(w * sn_j) * h
        else:
            lat, bend, wt = dazi_el[j] * sn_j, dinc_el[j], k_sign * w * sn_j
            n0 = math.hypot(t * lat, t * bend + wt)
            t_mid = t + 0.5 * (gravity + sign * mu_v * n0 * h)
            t = t + gravity + sign * mu_v * math.hypot(t_mid * lat, t_mid * bend + wt) * h
        tension[j] = t
    tension = tension[on_node]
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
) -> dict[str, FloatArray]:
    """Hook load [N] with the bit at each depth (string of that length, top pipe filling up).

    Returns
    -------
    dict
        ``{"depth": depths, mode: hook loads, ...}`` for every requested mode.
    """
    d = np.atleast_1d(np.asarray(depths, dtype=float))
    modes = tuple(modes)
    out: dict[str, FloatArray] = {"depth": d}
    for m in modes:
        _check_mode(m)
        out[m] = np.array([static_profile(case, m, mu, x, contact=contact).hookload for x in d])
    return out


def compare_measured(
    case: Case,
    csv_path: str | PathLike[str],
    mu: float | None = None,
    contact: str | None = None,
) -> dict[str, Any]:
    """Compare field hook loads with the model, as in a field-data validation.

    The CSV has columns ``depth`` (bit depth, default unit m) and ``hookload``
    (default unit kN), units in brackets, and an optional ``mode`` column
    ("drilling" when absent or empty).

    Returns
    -------
    dict
        ``depth`` [m], ``mode``, ``measured`` and ``model`` [N], signed
        ``error_pct`` = 100·(model − measured)/measured, ``max_abs_error_pct``,
        ``mean_abs_error_pct``, ``n``, ``mu``, ``contact``.

    Raises
    ------
    CaseError
        Bad file, unknown mode, non-positive hook load or depth beyond the well
        (naming the file and line).
    """
    cols = (
        ColumnSpec("depth", "m", "m", aliases=("md", "bit_depth")),
        ColumnSpec("hookload", "N", "kN", aliases=("hook_load", "hkld")),
        ColumnSpec("mode", None, required=False),
    )
    data, lines = read_csv_table(csv_path, cols)
    depth, measured = data["depth"], data["hookload"]
    if depth.size == 0:
        raise CaseError("no data rows", file=csv_path)
    modes = [str(m).strip() or "drilling" for m in data.get("mode", ["drilling"] * depth.size)]
    for k, line in enumerate(lines):
        if modes[k] not in MODES:
            raise CaseError(
                f"mode must be one of {', '.join(MODES)}, got {modes[k]!r}",
                key="mode",
                file=csv_path,
                line=int(line),
            )
        if not 0 < depth[k] <= case.well.total_depth:
            raise CaseError(
                f"depth must be in (0, {case.well.total_depth:g}] m",
                key="depth",
                file=csv_path,
                line=int(line),
            )
        if not measured[k] > 0:
            raise CaseError("hookload must be > 0", key="hookload", file=csv_path, line=int(line))
    cache: dict[tuple[float, str], float] = {}
    model = np.empty_like(measured)
    for k in range(depth.size):
        key = (float(depth[k]), modes[k])
        if key not in cache:
            cache[key] = static_profile(case, modes[k], mu, key[0], contact=contact).hookload
        model[k] = cache[key]
    err = 100.0 * (model - measured) / measured
    return {
        "depth": depth,
        "mode": modes,
        "measured": measured,
        "model": model,
        "error_pct": err,
        "max_abs_error_pct": float(np.max(np.abs(err))),
        "mean_abs_error_pct": float(np.mean(np.abs(err))),
        "n": int(depth.size),
        "mu": case.friction.mu if mu is None else float(mu),
        "contact": case.friction.contact if contact is None else contact,
    }
