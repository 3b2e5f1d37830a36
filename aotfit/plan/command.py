"""The ``aotfit plan`` command line for a set of logs and a model, for other tools to print.

``aotsim`` prints it beside a flagged ΔWOB row ("the test that would shrink it");
this module knows nothing of aotsim.
"""

from __future__ import annotations

import shlex
from typing import Any, Iterable, Mapping


def speed_text(speed: float) -> str:
    """A speed [m/s] as the command takes it: ``"300 mm/s"``."""
    return f"{1e3 * float(speed):.4g} mm/s"


def plan_command(
    logs: Iterable[str],
    model: str,
    field_speed: float,
    *,
    target: float | None = None,
    max_speed: float | None = None,
    extra: Iterable[str] = (),
) -> str:
    """The exact ``aotfit plan`` command line for ``logs`` (paths) and ``model``.

    Parameters
    ----------
    logs : the log paths the fit was made from (in the order it was made).
    model : the model spec, e.g. ``"stribeck+viscous"`` (a ``replicate`` term is kept).
    field_speed : the wall's sliding speed [m/s]; written in mm/s.
    target : relative standard error to reach (omitted: the command's default 0.2).
    max_speed : the rig's top speed [m/s] (omitted: the field speed).
    extra : further arguments, e.g. ``["--seed", "3"]`` or log options.

    >>> plan_command(["a b.csv"], "stribeck+viscous", 0.3)
    "aotfit plan 'a b.csv' --model stribeck+viscous --field-speed '300 mm/s'"
    """
    parts = ["aotfit", "plan", *[str(p) for p in logs], "--model", str(model)]
    parts += ["--field-speed", speed_text(field_speed)]
    if target is not None:
        parts += ["--target", f"{float(target):g}"]
    if max_speed is not None:
        parts += ["--max-speed", speed_text(max_speed)]
    parts += [str(e) for e in extra]
    return " ".join(shlex.quote(p) for p in parts)


def plan_command_for_set(
    pset: Mapping[str, Any],
    field_speed: float,
    *,
    add_terms: Iterable[str] = (),
    target: float | None = None,
    max_speed: float | None = None,
) -> str:
    """The ``aotfit plan`` command for a parameter set of ``aotfit db export`` (what aotsim
    reads): its logs (``provenance.logs[].path``, in order), its model, its seed.

    ``add_terms`` adds terms to the model first: a term the diagnosis tested and did not
    count (``viscous`` on the OBM logs) is the one a plan must size a test for.

    Raises
    ------
    ValueError
        The set names no model or no log paths.
    """
    from aotfit.models import parse_spec

    prov = pset.get("provenance") or {}
    logs = [lg.get("path") for lg in (prov.get("logs") or pset.get("logs") or [])]
    if not pset.get("model") or not logs or not all(logs):
        raise ValueError("the parameter set names no model or no log paths: no plan command")
    model = parse_spec(str(pset["model"]))
    for term in add_terms:
        if not model.has(term):
            model = model.plus(term)
    seed = prov.get("seed")
    extra = ["--seed", str(int(seed))] if isinstance(seed, int) and seed != 0 else []
    return plan_command(
        logs, model.spec, field_speed, target=target, max_speed=max_speed, extra=extra
    )
