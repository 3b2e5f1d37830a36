"""The term registry: the names that model spec strings can use.

The built-in terms are defined (not registered) in :mod:`aotfit.models.static`,
:mod:`aotfit.models.dynamic`, :mod:`aotfit.models.ratestate` and
:mod:`aotfit.models.replicate`; this module
registers them on import, so the import graph runs one way::

    base  <-  static, dynamic, ratestate, replicate  <-  registry  <-  model

User terms (``--terms FILE``, :func:`aotfit.models.load_user_terms`) are
registered with :func:`register` and follow the built-ins in spec order.
"""

from __future__ import annotations

from aotfit.errors import ModelSpecError
from aotfit.models import dynamic, ratestate, replicate, static
from aotfit.models.base import Term

# Canonical order of built-in terms in a spec string; user terms follow in registration order.
BUILTIN_ORDER = (
    "coulomb",
    "stribeck",
    "asymmetry",
    "replicate",
    "drift",
    "load_exponent",
    "rate_state",
    "rate_state_slip",
    "state2",
    "rig_stiffness",
    "slip_hardening",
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


def unregister(name: str) -> None:
    """Remove a user term (tests, and a terms file loaded again)."""
    REGISTRY.pop(name, None)
    if name in _ORDER and name not in BUILTIN_ORDER:
        _ORDER.remove(name)


def get_term(name: str) -> Term:
    """The registered term called ``name``; :class:`ModelSpecError` when there is none."""
    try:
        return REGISTRY[name]
    except KeyError:
        known = ", ".join(_ORDER)
        raise ModelSpecError(f"unknown term {name!r}; known terms: {known}") from None


def all_terms() -> list[Term]:
    """Every registered term, in canonical spec order."""
    return [REGISTRY[n] for n in _ORDER if n in REGISTRY]


def sort_key(term: Term) -> tuple[int, int]:
    """Position of a term in a canonical spec: by role, then in registry order."""
    role_rank = {"level": 0, "modifier": 1, "dynamics": 2, "additive": 3}[term.role]
    return (role_rank, _ORDER.index(term.name))


for _term in (*static.TERMS, replicate.REPLICATE, *ratestate.TERMS, *dynamic.TERMS):
    register(_term)
