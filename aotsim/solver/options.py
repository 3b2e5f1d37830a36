"""Options of a run: :class:`SolverOptions` (numerics, mode, backend; the case fills the rest).

Read by :func:`aotsim.solver.problem.problem_from_case` (numerics, mode,
contact, steady rule) and :func:`aotsim.solver.run` (backend). A module of its
own so that problem building and the front end can both import it.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["SolverOptions"]


@dataclass(frozen=True)
class SolverOptions:
    """Numerical and operating options of a run (case values fill the ``None`` ones).

    Attributes
    ----------
    ds : float or None
        Largest node spacing [m]; default ``numerics.ds``.
    dt : float or None
        Time step [s]; above the stability limit → :class:`~aotsim.errors.UnstableStepError`.
        Default: ``cfl_safety`` × limit, rounded down so a period is a whole
        number of steps.
    cfl_safety : float or None
        Safety factor on the limit.
    settle_time : float or None
        Time before averaging [s].
    averaging_cycles : int or None
        Whole excitation periods averaged.
    simulate_time : float or None
        Total time [s] (at least settle + averaging).
    mode : {"displacement", "force"}
        ``displacement``: hook lowered at ROP, WOB a known force (the study).
        ``force``: hook load held at its pre-excitation value, bit on a rock
        spring whose face advances at ROP; the WOB change is simulated.
    contact : str or None
        Normal-force model ("soft_string", "johancsik", "study"); default the case's.
    rock_stiffness : float
        Rock spring at the bit in force mode [N/m].
    records_per_period : int
        Recorded samples per excitation period (at least).
    backend : {"numba", "numpy"}
        Compiled kernel or the numpy twin.
    fast : bool
        Use the vectorisable Stribeck form (:mod:`aotfit.models.fast`).
    check_every : int
        Steps between NaN / blow-up scans.
    steady_tol : float, None or "case"
        Run until the averaging window is steady (see
        :func:`aotsim.solver.simulate`): the remaining drift of ΔWOB, estimated
        from the creep of the bit, below ``steady_tol`` × ΔWOB. ``None``: one
        window right after ``settle_time`` (the fixed rule; fast, but not
        steady on a long string). ``"case"`` (default): the case's
        ``numerics.steady_tol`` (0.01 unless set).
    max_settle_time : float or None
        Longest settle time [s] the steady rule may use; a run that is still
        creeping then is flagged (``SimResult.settled`` False, a note).
        ``None``: the case's ``numerics.max_settle_time`` (200 s unless set).
    update_contact : bool
        Recompute the contact force from the mean tension after every block of
        the steady rule (:mod:`aotsim.solver.contact`); False keeps it at the
        steady tension's.
    steady_rule : {"extrapolate", "window"}
        How the steady rule ends (:mod:`aotsim.solver.steady_rule`):
        ``"extrapolate"`` (default) stops as soon as the creep of ΔWOB towards
        its steady value can be extrapolated (an exponential fitted to the
        window means) or the window is steady; ``"window"`` waits until the
        window itself is steady (the reference; up to 3× longer).
    """

    ds: float | None = None
    dt: float | None = None
    cfl_safety: float | None = None
    settle_time: float | None = None
    averaging_cycles: int | None = None
    simulate_time: float | None = None
    mode: str = "displacement"
    contact: str | None = None
    rock_stiffness: float = 5.0e7
    records_per_period: int = 32
    backend: str = "numba"
    fast: bool = True
    check_every: int = 64
    steady_tol: float | None | str = "case"
    max_settle_time: float | None = None
    update_contact: bool = True
    steady_rule: str = "extrapolate"
