"""Replicate scatter as a nuisance: one friction-level multiplier per log, mean 1.

Replicate tests of one steel–fluid–rock combination never give quite the same
friction level: the specimens, the rock samples and the run-in differ by a few
per cent. A model shared by the logs cannot remove that scatter, and when
whole logs are held out it dominates the cross-validated error, hiding the
effects the logs do share. The ``replicate`` term gives every log g its own
level factor::

    L -> L·(1 + e_g),   e_G = -(e_1 + … + e_{G-1})

so the factors average to one and the shared parameters keep their meaning
(the level of the *mean* replicate). The G − 1 free deviations ``rep_1`` …
``rep_{G-1}`` [-] are created when the model is bound to the data
(:meth:`aotfit.models.Model.bound`); the last one is derived and reported as
``rep_G`` (not varied, its standard error from the covariance). With one log
the term has no parameters and does nothing.

The solver never sees the term: the field answer uses the mean replicate
(:mod:`aotsim.case.friction` drops it).
"""

from __future__ import annotations

import numpy as np

from aotfit.models.base import ParamSpec, Term

#: largest relative level deviation of one replicate
MAX_DEVIATION = 0.5


def replicate_params(n_groups: int) -> tuple[ParamSpec, ...]:
    """The free deviations ``rep_1 … rep_{n_groups-1}`` of a model bound to ``n_groups`` logs."""
    return tuple(
        ParamSpec(
            f"rep_{g}",
            "-",
            0.0,
            -MAX_DEVIATION,
            MAX_DEVIATION,
            doc=f"relative friction-level deviation of log {g}",
        )
        for g in range(1, n_groups)
    )


def deviations(p: dict, n_groups: int) -> np.ndarray:
    """All ``n_groups`` deviations e_g (the last one minus the sum of the others)."""
    free = np.array([p[f"rep_{g}"] for g in range(1, n_groups)], dtype=float)
    return np.concatenate([free, [-free.sum()]])


def replicate_ref(level: np.ndarray, ctx, p: dict) -> np.ndarray:
    """L·(1 + e_g) with g the log of each sample (numpy reference)."""
    n_groups = 1 + sum(1 for k in p if k.startswith("rep_"))
    if n_groups == 1:
        return level
    return level * (1.0 + deviations(p, n_groups)[ctx.group])


REPLICATE = Term(
    name="replicate",
    role="modifier",
    stage="level",
    params=(),
    reference=replicate_ref,
    builtin=True,
    summary="L -> L·(1 + e_g) per log g, Σ e_g = 0 (replicate scatter, a nuisance)",
    needs="replicates",
    doc=(
        "Replicate scatter: one level factor per log, averaging to one. A nuisance"
        " term: it lets the shared terms be tested with the scatter in place."
    ),
)
