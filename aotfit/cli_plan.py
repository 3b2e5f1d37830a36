"""``aotfit plan``: a thin command over :func:`aotfit.plan.plan`.

Parses the options (speeds with their units, as ``--normal-load`` parses a force),
calls the library, prints a text table or, with ``--json``, one JSON object. Bad
input prints one line on stderr and exits with code 2. ``COMMANDS`` lists it for the
``aotfit`` group.
"""

from __future__ import annotations

import click

from aotfit.cli_common import log_options, read_inputs
from aotfit.cli_diagnose import _input_errors
from aotfit.jsonout import dumps as _dump


def _speed(text: str, option: str) -> float:
    from aotfit.logs.names import _SPEED
    from aotfit.logs.units import _parse_quantity

    value = _parse_quantity(text, _SPEED, option)
    if not value > 0:
        raise ValueError(f"{option}: expected a positive speed, got {text!r}")
    return value


@click.command()
@click.argument("logs", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option("--model", "spec", required=True, help="Model spec, e.g. 'stribeck+viscous'.")
@click.option(
    "--field-speed",
    required=True,
    metavar="SPEED",
    help="The wall's sliding speed with its unit, e.g. '300 mm/s'.",
)
@click.option(
    "--target",
    type=float,
    default=0.2,
    show_default=True,
    help="Relative standard error a parameter must reach.",
)
@click.option(
    "--max-speed",
    metavar="SPEED",
    help="The rig's top sliding speed with its unit, e.g. '100 mm/s'. [default: the field speed]",
)
@click.option(
    "--max-stages",
    type=click.IntRange(1, 6),
    default=4,
    show_default=True,
    help="Most velocity stages of the new test.",
)
@click.option(
    "--max-stage-s",
    type=float,
    default=600.0,
    show_default=True,
    help="Longest stage of the new test [s].",
)
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the particle swarm.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@log_options
@_input_errors
def plan(
    logs,
    spec,
    field_speed,
    target,
    max_speed,
    max_stages,
    max_stage_s,
    seed,
    as_json,
    terms_file,
    log_opts,
):
    """The tribometer test that would pin what LOGS cannot, at the field speed.

    Fits --model to LOGS (as `aotfit fit` does), flags every parameter whose relative
    standard error is above --target or that sits at a bound (unidentified), or whose
    term matters at --field-speed beyond the fastest speed the logs reach (extrapolated),
    and for each prints the cheapest new test (stage speeds, stage length) whose Fisher
    information, at the logs' own noise and sampling, brings it under --target. See
    docs/plan.md.
    """
    from aotfit.models import parse_spec
    from aotfit.plan import format_plan
    from aotfit.plan import plan as run_plan

    v_field = _speed(field_speed, "--field-speed")
    v_max = _speed(max_speed, "--max-speed") if max_speed else None
    parse_spec(spec)  # a malformed spec fails before the logs are read
    data = read_inputs(logs, terms_file, log_opts)
    result = run_plan(
        spec,
        data,
        v_field,
        target=target,
        max_speed=v_max,
        max_stages=max_stages,
        max_stage_s=max_stage_s,
        seed=seed,
    )
    click.echo(_dump(result.to_dict()) if as_json else format_plan(result))


COMMANDS = [plan]
