"""A user-defined friction term (the worked example of docs/models.md).

Use it with ``--terms examples/my_terms.py``:

    aotfit models --terms examples/my_terms.py
    aotfit fit LOG --model stribeck+quadratic_drag --terms examples/my_terms.py
"""

import numpy as np

from aotfit.models import ParamSpec, Term


def quadratic_drag(ctx, p):
    """F_add = c_q·v·|v| [N]; c_q [N·s²/m²]."""
    return p["c_q"] * ctx.v * np.abs(ctx.v)


QUADRATIC_DRAG = Term(
    name="quadratic_drag",
    role="additive",
    params=(
        ParamSpec(
            "c_q", "N·s²/m²", 0.0, 0.0, 1e7, force_scaled=True, doc="quadratic drag coefficient"
        ),
    ),
    reference=quadratic_drag,
    summary="F -> F + c_q·v·|v|",
    doc="Hydrodynamic drag growing with the square of the sliding speed.",
)
