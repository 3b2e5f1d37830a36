"""The search space of a fit: hard bounds, the search box, and the maps between scales.

Three coordinates describe a parameter vector:

* **values** in SI, as the model takes them;
* **internal** variables of the least squares: log10 of the value for
  parameters searched on a log scale (positive scale parameters that span
  decades: ``v_s``, ``tau``, ``d_c``, ``sigma0``), the value itself otherwise;
* the **unit cube** of the particle swarm, spanning the *search box*.

The hard bounds are the parameters' own (:class:`aotfit.models.ParamSpec`),
except for a fit of force *levels* (target ``"force_level"``, no normal force
known): a friction-coefficient parameter (``level_scaled``) is then a force,
and its bounds are the coefficient bounds times the force scale of the data,
S = the 99th percentile of |F| (so ``mu_c`` may range over 0.001·S … 1.5·S).

The search box is the part of the bounds the data make sense of: additive
force terms get a box scaled to the data (``c_v``, ``sigma1`` up to
2·range(F)/max|v|, ``f0`` within ±range(F)/2), and the drift time constant
``tau`` lies between 2 sample steps and 10 test durations (beyond, the drift is
a straight line or a jump the data cannot tell apart); elsewhere it is the bounds.
"""

from __future__ import annotations

import math

import numpy as np

from aotfit.data import FitData
from aotfit.models import Model


def force_scale(data: FitData) -> float:
    """S: the force scale of a force-level fit [N] (99th percentile of |F|)."""
    y = np.abs(np.asarray(data.y, dtype=float))
    s = float(np.quantile(y, 0.99)) if y.size else 0.0
    return s if s > 0 and math.isfinite(s) else 1.0


class SearchSpace:
    """Bounds and scales of one model on one data set (see the module docstring)."""

    def __init__(self, model: Model, data: FitData):
        self.model = model
        self.specs = model.param_specs
        self.names = tuple(p.name for p in self.specs)
        self.log = np.array([p.log for p in self.specs], dtype=bool)
        lower = np.array([p.lower for p in self.specs], dtype=float)
        upper = np.array([p.upper for p in self.specs], dtype=float)
        default = np.array([p.default for p in self.specs], dtype=float)
        self.scale = force_scale(data) if data.target == "force_level" else 1.0
        if data.target == "force_level":  # user bounds are in the fit's units (N) already
            user = model.user_bounds
            lvl = np.array([p.level_scaled and p.name not in user for p in self.specs], dtype=bool)
            lower[lvl] *= self.scale
            upper[lvl] *= self.scale
            default[lvl] *= self.scale
        self.lower, self.upper, self.default = lower, upper, default
        lo, hi = lower.copy(), upper.copy()
        span = float(np.ptp(data.y)) or 1.0
        vmax = float(np.max(np.abs(data.series.v))) or 1.0
        for i, p in enumerate(self.specs):
            if p.name in ("c_v", "sigma1"):
                hi[i] = min(hi[i], 2.0 * span / vmax)
            elif p.name == "f0":
                lo[i], hi[i] = max(lo[i], -0.5 * span), min(hi[i], 0.5 * span)
            elif p.name == "tau":
                t, dt = data.series.t, data.series.dt
                duration = float(np.ptp(t)) if t.size else 0.0
                steps = dt[dt > 0]
                step = float(np.median(steps)) if steps.size else 0.0
                if duration > 0 and step > 0:
                    lo[i] = min(max(lo[i], 2.0 * step), hi[i])
                    hi[i] = max(min(hi[i], 10.0 * duration), lo[i])
        self.box_lo, self.box_hi = lo, hi

    @property
    def k(self) -> int:
        return len(self.specs)

    # ------------------------------------------------------------------ unit cube
    def from_unit(self, U: np.ndarray) -> np.ndarray:
        """Values of points of the unit cube (rows of ``U``, or one vector)."""
        lo = np.where(self.log, self.box_lo, 1.0)
        hi = np.where(self.log, self.box_hi, 1.0)
        lg = np.exp(np.log(lo) + U * (np.log(hi) - np.log(lo)))
        return np.where(self.log, lg, self.box_lo + U * (self.box_hi - self.box_lo))

    def to_unit(self, x: np.ndarray) -> np.ndarray:
        """Position of values in the unit cube of the search box (clipped to it)."""
        x = np.clip(np.asarray(x, dtype=float), self.lower, self.upper)
        with np.errstate(divide="ignore", invalid="ignore"):
            lo = np.where(self.log, np.log(np.where(self.log, self.box_lo, 1.0)), self.box_lo)
            hi = np.where(self.log, np.log(np.where(self.log, self.box_hi, 1.0)), self.box_hi)
            xx = np.where(self.log, np.log(np.where(self.log, x, 1.0)), x)
            u = np.where(hi > lo, (xx - lo) / (hi - lo), 0.5)
        return np.clip(u, 0.0, 1.0)

    # ------------------------------------------------------------------ least-squares variables
    def to_internal(self, x: np.ndarray) -> np.ndarray:
        x = np.clip(np.asarray(x, dtype=float), self.lower, self.upper)
        return np.where(self.log, np.log10(np.where(self.log, x, 1.0)), x)

    def from_internal(self, z: np.ndarray) -> np.ndarray:
        z = np.asarray(z, dtype=float)
        return np.where(self.log, 10.0 ** np.where(self.log, z, 0.0), z)

    def internal_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo = np.where(self.log, np.log10(np.where(self.log, self.lower, 1.0)), self.lower)
        hi = np.where(self.log, np.log10(np.where(self.log, self.upper, 1.0)), self.upper)
        return lo, hi

    # ------------------------------------------------------------------ helpers
    def clip(self, x: np.ndarray) -> np.ndarray:
        return np.clip(np.asarray(x, dtype=float), self.lower, self.upper)

    def defaults(self) -> dict[str, float]:
        """Default values, in this fit's units."""
        return dict(zip(self.names, map(float, self.default)))

    def vector(self, values) -> np.ndarray:
        """A parameter vector from a (partial) mapping; missing names take the defaults."""
        if isinstance(values, np.ndarray):
            return self.model.vector(values)
        d = self.defaults()
        unknown = set(values) - set(d)
        if unknown:
            raise ValueError(f"{self.model.spec}: unknown parameters {sorted(unknown)}")
        d.update({k: float(v) for k, v in values.items()})
        return np.array([d[n] for n in self.names])

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` points drawn uniformly in the unit cube, as values (rows)."""
        return self.from_unit(rng.random((n, self.k)))
