"""The contact force follows the mean tension of the run (the steady rule's blocks).

Before the excitation the contact force per length N comes from the steady
tension (:func:`aotsim.solver.problem.steady_state`). With the oscillator on,
the friction relief changes the mean tension, and where the hole curves the
contact force moves with it (soft-string N = |T·θ′ − q·sin θ|). So after every
block of the steady rule (:mod:`aotsim.solver.steady_rule`,
``averaging_cycles`` periods) the contact force is recomputed from that
block's mean tension (each node from the link below it, the bit from the mean
WOB, as in the steady state) and the kernel's contact arrays are updated in
place: N·ℓ, b·N·ℓ, the pre-sliding stiffness and damping σ·N·ℓ, and the
velocity-update coefficients a, b, 1/b (viscous friction c_v·N·ℓ is part of
the centred damping).

Which mean tension: the one with the hook load held at its pre-excitation
value, i.e. with the relief turned into WOB, as the driller uses it. In force
mode that is the run's own mean tension. In displacement mode the relief shows
as a hook-load gain ΔH instead, and for a given friction the two boundary
conditions differ by exactly that uniform shift of the tension, so the update
uses T_mean − ΔH. (Updating with the displacement run's T_mean itself would
decompress the build by ΔH and relieve its contact too, a relief the driller
never gets: he slacks off to turn the hook-load gain into WOB. On JHW-X that
reading would add about 40 % to ΔWOB.)

The mean tension settles with the creep of the string (τ ≈ 10–20 s on JHW-X),
far slower than a block (0.6 s), so a block's mean is the mean tension. The
"before" friction of ΔWOB stays the steady one. The contact model ``study``
(N = q·sin θ) does not depend on the tension and is not updated; nor is the
fixed window (``steady_tol=None``: verification problems).
``SolverOptions(update_contact=False)`` keeps N frozen. A change below
:data:`MIN_CHANGE` of the largest node contact force is not applied.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

__all__ = ["contact_updater", "MIN_CHANGE"]

#: an update smaller than this (relative to the largest node contact force) is skipped, so a
#: vibration below the sliding velocity leaves the friction exactly as it was
MIN_CHANGE = 1e-3


def contact_updater(pb: Any, consts: tuple) -> Callable[[Any], None] | None:
    """A callable ``update(state)`` for the end of a block, or None when N stays frozen."""
    if not getattr(pb, "update_contact", False) or pb.contact == "study":
        return None
    from aotsim.hookload.static import contact_force

    ch, wf, dt = pb.chain, pb.friction, pb.dt
    hook_pre = pb.steady.hookload if pb.drive.hook_load is None else pb.drive.hook_load
    _k, a, b, ib, _g0, nl, bn, s0n, s1n = consts[:9]  # the layout of state._arrays

    def update(state: Any) -> None:
        nw = state.acc[0]
        if not nw > 0:
            return
        u_mean = state.uacc / nw
        gain = state.acc[1] / nw - hook_pre  # 0 in force mode (the hook load is held)
        t_below = np.r_[ch.k_right[:-1] * np.diff(u_mean), -state.acc[2] / nw] - gain
        normal = np.asarray(
            contact_force(t_below, ch.q, ch.inc, ch.dinc_ds, ch.dazi_ds, pb.contact), float
        )
        node = normal * ch.length
        if np.max(np.abs(node - nl)) <= MIN_CHANGE * max(float(np.max(np.abs(nl))), 1e-300):
            return  # the mean tension has not moved the contact: keep the arrays as they are
        damping = ch.damping_fluid + wf.c_v_per_n * node
        beta = damping * dt / (2.0 * ch.mass)
        a[:] = (1.0 - beta) / (1.0 + beta)
        b[:] = dt / (ch.mass * (1.0 + beta))
        ib[:] = 1.0 / b
        nl[:] = node
        bn[:] = b * node
        s0n[:] = wf.sigma0_per_n * node
        s1n[:] = wf.sigma1_per_n * node
        state.steady["normal_avg"] = normal

    return update
