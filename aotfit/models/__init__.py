"""Friction-model library: terms, spec strings, evaluation.

>>> from aotfit.models import parse_spec
>>> parse_spec("viscous + stribeck").spec
'stribeck+viscous'
"""

from aotfit.models import _stale_cache  # noqa: F401  (first: before any kernel loads)
from aotfit.models.base import ParamSpec, Term
from aotfit.models.registry import REGISTRY, all_terms, get_term, register, unregister
from aotfit.models.engine import Series, velocity_resolution
from aotfit.models.model import Model, load_user_terms, parse_spec

__all__ = [
    "REGISTRY",
    "Model",
    "ParamSpec",
    "Series",
    "Term",
    "all_terms",
    "get_term",
    "load_user_terms",
    "parse_spec",
    "register",
    "unregister",
    "velocity_resolution",
]
