"""A user friction term for ``aotfit --terms``: hydrodynamic friction growing with √|v|.

In a lubricated contact the film thickness, and with it the shear force of the
fluid, often grows like the square root of the sliding speed rather than
linearly (elastohydrodynamic regime)::

    F -> F + c_h·sgn(v)·√|v|        c_h [N·(s/m)^½]

A term is a :class:`aotfit.models.Term`: a name, a role in the evaluation
pipeline (here "additive": added to the force), its parameters with unit,
default and bounds, and a numpy reference ``reference(ctx, p)`` that returns the
added force for every sample (``ctx.v`` is the velocity in m/s). The default
must switch the term off (c_h = 0), so that ``aotfit diagnose`` starts its
refit from the model without the term. Load the file with ``--terms`` (or
:func:`aotfit.models.load_user_terms`) and every ``diagnose`` considers it.
"""

import numpy as np

from aotfit.models import ParamSpec, Term


def sqrt_viscous_ref(ctx, p):
    return p["c_h"] * np.sign(ctx.v) * np.sqrt(np.abs(ctx.v))


SQRT_VISCOUS = Term(
    name="sqrt_viscous",
    role="additive",
    params=(
        ParamSpec(
            "c_h", "N·(s/m)^½", 0.0, 0.0, 1e3, force_scaled=True, doc="hydrodynamic coefficient"
        ),
    ),
    reference=sqrt_viscous_ref,
    summary="F -> F + c_h·sgn(v)·√|v|",
    doc="Elastohydrodynamic film friction growing with the square root of the speed.",
)
