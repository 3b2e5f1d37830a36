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
numba scalar kernels that the drill-string solver reuses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

from aotfit.errors import ModelSpecError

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
    doc: str = ""

    def __post_init__(self) -> None:
        if not (self.lower <= self.default <= self.upper):
            raise ValueError(f"parameter {self.name}: default {self.default} outside bounds")
        if self.log and self.lower <= 0:
            raise ValueError(f"parameter {self.name}: log scale needs a positive lower bound")

    def unit_for(self, target: str) -> str:
        """Unit of the parameter when the fit target is ``"force"`` or ``"coefficient"``."""
        if target == "coefficient" and self.force_scaled:
            return "1/N" if self.unit == "-" else f"{self.unit}/N"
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
        names to floats, ``ctx`` is a :class:`aotfit.models.engine.Context`):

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


# Canonical order of built-in terms in a spec string; user terms follow in registration order.
BUILTIN_ORDER = (
    "coulomb",
    "stribeck",
    "asymmetry",
    "drift",
    "load_exponent",
    "rate_state",
    "dahl",
    "lugre",
    "viscous",
    "offset",
)
_ORDER: list[str] = list(BUILTIN_ORDER)
REGISTRY: dict[str, Term] = {}


def register(term: Term, *, replace: bool = False) -> Term:
    """Add a term to the registry so that spec strings can name it."""
    if term.name in REGISTRY and not replace:
        if REGISTRY[term.name] is term:
            return term
        raise ModelSpecError(f"a term named {term.name!r} is already registered")
    if term.name not in _ORDER:
        _ORDER.append(term.name)
    REGISTRY[term.name] = term
    return term


def get_term(name: str) -> Term:
    _ensure_builtins()
    try:
        return REGISTRY[name]
    except KeyError:
        known = ", ".join(_ORDER)
        raise ModelSpecError(f"unknown term {name!r}; known terms: {known}") from None


def all_terms() -> list[Term]:
    _ensure_builtins()
    return [REGISTRY[n] for n in _ORDER if n in REGISTRY]


def _ensure_builtins() -> None:
    if "coulomb" not in REGISTRY:
        from aotfit.models import dynamic, static  # noqa: F401  (registers on import)


def sort_key(term: Term) -> tuple[int, int]:
    role_rank = {"level": 0, "modifier": 1, "dynamics": 2, "additive": 3}[term.role]
    return (role_rank, _ORDER.index(term.name))


def isclose_bound(value: float, bound: float, span: float) -> bool:
    """True when ``value`` lies within 0.1 % of the bound range of ``bound``."""
    return math.isfinite(value) and abs(value - bound) <= 1e-3 * span
