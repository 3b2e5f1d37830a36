"""Friction-model library: terms, spec strings, evaluation.

>>> from aotfit.models import parse_spec
>>> parse_spec("viscous + stribeck").spec
'stribeck+viscous'
"""

from aotfit.models.base import REGISTRY, ParamSpec, Term, all_terms, get_term, register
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
    "velocity_resolution",
]
