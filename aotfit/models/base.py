"""Building blocks of the friction-model library: parameters, terms, the registry.

A friction model is a sum of *terms* named in a spec string such as
``"stribeck+asymmetry+dahl+viscous"``. Every term plays one *role* in the
evaluation pipeline (see :mod:`aotfit.models.engine` for the formulas)::

    speed = |v|
    mu    = level(speed)                       role "level"     (coulomb | stribeck)
    mu    = mu + modifiers on mu               role "modifier", stage "mu"     (drift, rate_state)
    Neff  = modifier on the normal force       role "modifier", stage "normal" (load_exponent)
    L     = mu * Neff * modifiers on L         role "modifier", stage "level"  (asymmetry)
    F     = dynamics(L, v, x)                  role "dynamics"  (dahl | lugre; static: L*sgn v)
    F     = F + additive terms                 role "additive"  (viscous, offset)

A term carries its parameters (:class:`ParamSpec`, with unit, default and
bounds), a readable numpy reference implementation and, for the built-in terms,
numba scalar kernels that the drill-string solver reuses. The registry that
spec strings look terms up in is :mod:`aotfit.models.registry`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

ROLES = ("level", "modifier", "dynamics", "additive")
STAGES = ("mu", "normal", "level")


@dataclass(frozen=True)
class ParamSpec:
    """One model parameter.

    Parameters
    ----------
    name : str
        Identifier, unique within a model (``mu_c``, ``v_s`` ...).
    unit : str
        SI unit of the value when the fit target is a force (``"-"`` for
        dimensionless). When a model is fitted to friction *coefficients*
        (curve logs), parameters marked ``force_scaled`` are per newton of
        normal force: their unit is divided by N.
    default : float
        Starting value and value used when the term is added to a model.
    lower, upper : float
        Hard bounds used by both PSO and least squares.
    log : bool
        Search on a logarithmic scale (parameters spanning decades). Requires
        ``lower > 0``.
    force_scaled : bool
        The parameter is a force-like quantity (N, N/m, N·s/m).
    level_scaled : bool
        The parameter is a friction coefficient, multiplied by the normal force
        in the friction force (``mu_c``, ``mu_s``, ``d_mu``, ``a``, ``b``). When a
        log carries no normal force, the fit is of force *levels* (target
        ``"force_level"``): such a parameter is then a force [N].
    doc : str
        One-line meaning.
    """

    name: str
    unit: str
    default: float
    lower: float
    upper: float
    log: bool = False
    force_scaled: bool = False
    level_scaled: bool = False
    doc: str = ""

    def __post_init__(self) -> None:
        if not (self.lower <= self.default <= self.upper):
            raise ValueError(f"parameter {self.name}: default {self.default} outside bounds")
        if self.log and self.lower <= 0:
            raise ValueError(f"parameter {self.name}: log scale needs a positive lower bound")

    def unit_for(self, target: str) -> str:
        """Unit of the parameter for a fit target ``"force"``, ``"coefficient"`` or
        ``"force_level"`` (no normal force known: coefficients become forces in N)."""
        if target == "coefficient" and self.force_scaled:
            return "1/N" if self.unit == "-" else f"{self.unit}/N"
        if target == "force_level" and self.level_scaled:
            return "N"
        return self.unit

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "unit": self.unit,
            "default": self.default,
            "lower": self.lower,
            "upper": self.upper,
            "log": self.log,
            "force_scaled": self.force_scaled,
            "level_scaled": self.level_scaled,
            "doc": self.doc,
        }


@dataclass(frozen=True)
class Term:
    """A friction-model term.

    Parameters
    ----------
    name : str
        Name used in spec strings.
    role : {"level", "modifier", "dynamics", "additive"}
        Where the term acts in the evaluation pipeline.
    params : tuple of ParamSpec
        The term's parameters.
    reference : callable
        Numpy reference implementation. Signature by role (``p`` maps parameter
        names to floats, ``ctx`` is a :class:`aotfit.models.reference.Context`):

        - level: ``reference(speed, p) -> mu``
        - modifier: ``reference(value, ctx, p) -> value`` where ``value`` is
          ``mu``, the normal force or the level, according to ``stage``
        - dynamics: ``reference(L, ctx, p) -> F`` (sequential over samples)
        - additive: ``reference(ctx, p) -> F_add``
    stage : str
        For modifiers: ``"mu"``, ``"normal"`` or ``"level"``.
    kernels : dict
        Numba scalar kernels by name (built-in terms); empty for user terms.
    builtin : bool
        Evaluated by the fused numba engine.
    summary : str
        One-line meaning (the formula), shown by ``aotfit models``.
    needs : str
        Data condition for the term to be identifiable: ``""`` (always),
        ``"varying_load"``, ``"time"`` or ``"transients"``. The diagnoser
        uses it to decide whether the term is a candidate.
    """

    name: str
    role: str
    params: tuple[ParamSpec, ...]
    reference: Callable[..., Any]
    stage: str = ""
    kernels: dict[str, Callable[..., Any]] = field(default_factory=dict, compare=False)
    builtin: bool = False
    summary: str = ""
    needs: str = ""
    doc: str = ""
    guess: Callable[..., dict[str, float]] | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if self.role not in ROLES:
            raise ValueError(f"term {self.name}: role must be one of {ROLES}, got {self.role!r}")
        if self.role == "modifier" and self.stage not in STAGES:
            raise ValueError(f"term {self.name}: modifier stage must be one of {STAGES}")
        if not self.name.isidentifier():
            raise ValueError(f"term name {self.name!r} is not an identifier")

    @property
    def param_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.params)

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "role": self.role,
            "stage": self.stage,
            "summary": self.summary,
            "builtin": self.builtin,
            "params": [p.to_dict() for p in self.params],
        }


def isclose_bound(value: float, bound: float, span: float) -> bool:
    """True when ``value`` lies within 0.1 % of the bound range of ``bound``."""
    return math.isfinite(value) and abs(value - bound) <= 1e-3 * span
