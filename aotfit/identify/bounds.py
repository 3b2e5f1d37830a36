"""User bounds of fitted parameters: ``--bound NAME=LOW:HIGH`` and a profile's ``[bounds]``.

The built-in bounds are physical for steel on rock in drilling fluid (``mu_c`` up to
1.5, ``mu_s`` up to 2). A polymer or an elastomer reaches μ 2–3, a clean metal pair in
vacuum more: such a fit needs wider bounds, given per parameter::

    --bound mu_c=0.001:4            # a friction coefficient: plain numbers
    --bound v_s=0.01mm/s:50mm/s     # with a unit of the parameter's dimension
    --bound c_v=0:500               # a bare number is in the parameter's SI unit

or once per rig in its profile (``[bounds] mu_c = "0.001:4"``); ``--bound`` wins.
The bounds are in the units the fit reports the parameter in (``aotfit models``; a
force level in N for a fit without a normal force, per newton for the force-like terms
of a coefficient fit). LOW < HIGH, both finite, LOW > 0 for a parameter searched on a
log scale. A bad spec or an unknown parameter raises :class:`BoundSpecError` (the CLI
prints it as one line and exits with 2).

What a fit does with a parameter that ends *at* a bound is in
:func:`aotfit.identify.checks.at_bounds`: the verdict of a diagnosis is then never
"adequate", and it suggests the ``--bound`` that widens the bound it hit
(:func:`suggest`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping

from aotfit.errors import ModelSpecError
from aotfit.models import ParamSpec, all_terms

_SPEC = re.compile(r"\s*([A-Za-z_][A-Za-z0-9_]*)\s*=\s*([^:]+?)\s*:\s*([^:]+?)\s*\Z")
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


class BoundSpecError(ModelSpecError):
    """A ``--bound`` (or profile ``[bounds]``) entry that cannot be used."""


def known_params() -> dict[str, ParamSpec]:
    """Every parameter of every registered term, by name (the replicate term's aside)."""
    out: dict[str, ParamSpec] = {}
    for term in all_terms():
        for p in term.params:
            out.setdefault(p.name, p)
    return out


def _pint_unit(unit: str) -> str:
    return "dimensionless" if unit in ("-", "") else unit.replace("·", "*").replace("½", "0.5")


def _value(text: str, p: ParamSpec, unit: str, where: str) -> float:
    """A number, or a number with a unit converted to ``unit`` (the fit's unit of ``p``)."""
    text = text.strip()
    if _NUMBER.fullmatch(text):
        return float(text)
    m = re.match(r"([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)\s*(.+)\Z", text)
    if not m:
        raise BoundSpecError(f"{where}: expected a number or a number with a unit, got {text!r}")
    from aotfit.logs.units import _ureg

    ureg = _ureg()
    try:
        q = ureg.Quantity(float(m.group(1)), ureg.parse_units(m.group(2).strip()))
        return float(q.to(ureg.parse_units(_pint_unit(unit))).magnitude)
    except Exception as exc:  # noqa: BLE001 - pint's errors vary; one line for the user
        raise BoundSpecError(
            f"{where}: {text!r} is not a value in {unit if unit != '-' else 'a pure number'} "
            f"({type(exc).__name__}: {exc})"
        ) from None


def parse_bound(
    text: str, target: str = "force", where: str = "--bound"
) -> tuple[str, float, float]:
    """``"NAME=LOW:HIGH"`` -> (name, low, high) in the fit's units of the parameter."""
    m = _SPEC.match(text or "")
    label = f"{where} {text!r}"
    if not m:
        raise BoundSpecError(
            f"{label}: expected NAME=LOW:HIGH, e.g. --bound mu_c=0.001:4 (see aotfit models)"
        )
    name = m.group(1)
    params = known_params()
    if name not in params:
        raise BoundSpecError(
            f"{label}: unknown parameter {name!r}; parameters: {', '.join(sorted(params))}"
        )
    p = params[name]
    unit = p.unit_for(target)
    lo, hi = (_value(m.group(i), p, unit, label) for i in (2, 3))
    if not (math.isfinite(lo) and math.isfinite(hi)) or not lo < hi:
        raise BoundSpecError(f"{label}: expected finite LOW < HIGH, got {lo:g} and {hi:g}")
    if p.log and lo <= 0:
        raise BoundSpecError(
            f"{label}: {name} is searched on a log scale: expected LOW > 0, got {lo:g}"
        )
    return name, lo, hi


def parse_bounds(
    texts: Iterable[str],
    target: str = "force",
    base: Mapping[str, tuple[float, float]] | None = None,
) -> dict[str, tuple[float, float]]:
    """Several ``--bound`` specs; later ones (and these over ``base``) win."""
    out = dict(base or {})
    for text in texts:
        name, lo, hi = parse_bound(text, target)
        out[name] = (lo, hi)
    return out


def suggest(name: str, lower: float, upper: float, side: str, log: bool) -> str:
    """The ``--bound`` that widens the bound a parameter hit (the other one kept).

    Upper: ×10 on a log scale, ×2 for a parameter that cannot be negative (1.5 -> 3 for
    ``mu_c``), else by the bounds' span. Lower: ÷10 on a log scale or for a positive
    linear bound, else by the span.
    """
    span = upper - lower
    if side == "upper":
        upper = upper * 10.0 if log else (2.0 * upper if lower >= 0 else upper + span)
    else:
        lower = lower / 10.0 if (log or lower > 0) else lower - span
    return f"--bound {name}={lower:g}:{upper:g}"
