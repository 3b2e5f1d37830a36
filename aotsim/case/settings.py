"""The solver's settings read from a case file: :class:`Numerics` and :class:`Friction`."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from aotsim.errors import CaseError, UnstableStepError

__all__ = ["Numerics", "Friction", "CONTACT_MODELS", "WOB_INDICES"]

#: Normal-force models understood by :func:`aotsim.hookload.static.contact_force`.
CONTACT_MODELS: tuple[str, ...] = ("soft_string", "johancsik", "study")
#: readings of the ΔWOB index, ``[wob] index`` (defined in :mod:`aotsim.solver.wob`):
#: ``net`` the relief of the signed mean wall friction (what the bit feels), ``static_to_dynamic``
#: the study's static friction of the string at rest against the mean |friction| with the tool
WOB_INDICES: tuple[str, ...] = ("net", "static_to_dynamic")


@dataclass(frozen=True)
class Numerics:
    """Discretisation and run-length settings for the solver.

    Attributes
    ----------
    ds : float
        Largest node spacing [m].
    dt : float or None
        Time step [s]; ``None`` → ``cfl_safety · ds / c_max``.
    cfl_safety : float
        Fraction of the CFL limit used when ``dt`` is None, in (0, 1].
    settle_time : float
        Time [s] simulated before averaging starts.
    averaging_cycles : int
        Number of oscillator periods averaged after settling.
    simulate_time : float or None
        Total simulated time [s]; ``None`` → settle + averaging cycles.
    steady_tol : float or None
        The solver runs past ``settle_time`` until the averaging window is
        steady: the remaining drift of ΔWOB (estimated from the creep of the
        bit) below ``steady_tol`` × ΔWOB. ``None``: one window right after
        ``settle_time`` (not steady on a long string; see docs/solver.md).
    max_settle_time : float
        Cap [s] of the steady rule; a run still creeping then is flagged.
    """

    ds: float = 1.0
    dt: float | None = None
    cfl_safety: float = 0.9
    settle_time: float = 5.0
    averaging_cycles: int = 10
    simulate_time: float | None = None
    steady_tol: float | None = 0.01
    max_settle_time: float = 200.0

    def time_step(self, wave_speed_max: float, ds: float | None = None) -> float:
        """Stable explicit step [s] for the largest wave speed c_max [m/s].

        ``dt_max = ds / c_max`` (CFL). A given ``dt`` above it raises
        :class:`UnstableStepError`; ``ds`` defaults to :attr:`ds` (pass the
        actual grid spacing).
        """
        dt_max = (self.ds if ds is None else ds) / wave_speed_max
        if self.dt is None:
            return self.cfl_safety * dt_max
        if self.dt > dt_max:
            raise UnstableStepError("numerics.dt exceeds the CFL limit", dt=self.dt, dt_max=dt_max)
        return self.dt

    def total_time(self, frequency: float) -> float:
        """Simulated time [s]: ``simulate_time`` or ``settle_time + averaging_cycles / f``."""
        if self.simulate_time is not None:
            return self.simulate_time
        return self.settle_time + self.averaging_cycles / frequency

    def to_dict(self) -> dict[str, Any]:
        """Plain dict, SI units."""
        return asdict(self)


@dataclass(frozen=True)
class Friction:
    """Default friction law and contact model.

    Attributes
    ----------
    model : str
        Friction model name (aotfit spec, e.g. "coulomb").
    params : dict of str to float
        Parameter values in SI (``{"mu_c": 0.25}``).
    contact : str
        Normal-force model, one of ``CONTACT_MODELS``.
    """

    model: str = "coulomb"
    params: dict[str, float] = field(default_factory=lambda: {"mu_c": 0.25})
    contact: str = "soft_string"

    @property
    def mu(self) -> float:
        """Coulomb coefficient used by the hook-load model (``params["mu_c"]``)."""
        if "mu_c" not in self.params:
            raise CaseError(
                f"model {self.model!r} has no mu_c for the hook load", key="friction.params"
            )
        return float(self.params["mu_c"])

    def to_dict(self) -> dict[str, Any]:
        """Plain dict."""
        return {"model": self.model, "params": dict(self.params), "contact": self.contact}
