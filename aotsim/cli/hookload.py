"""``aotsim hookload``: static hook loads against depth, measured trips, calibration.

What a field engineer brings: the well, the string and the mud weight (the
case file needs nothing else: :func:`aotsim.case.load_case` with
``purpose="hookload"``), and a trip sheet with bit depth, hook load and the
direction of each point (``pick-up``, ``slack-off``, ``rotating``; a file
without a ``mode`` column needs ``--mode``). ``--calibrate`` fits one
friction factor per direction and, when they disagree, tests what could make
them (:mod:`aotsim.hookload.calibrate`).
"""

from __future__ import annotations

import json
from typing import Any

import click

from aotfit.jsonout import jsonable
from aotsim.cli.common import SET_OPTION_HELP

_TABLE_MODES = (
    ("trip_in", "slack-off"),
    ("trip_out", "pick-up"),
    ("rotating", "rotating"),
    ("drilling", "drilling"),
)


def _block_weight(text: str | None) -> float:
    """``--block-weight``: a quantity (``25kN``, ``5600lbf``) or a bare number in kN."""
    if text is None:
        return 0.0
    from aotsim.units import parse_quantity

    try:
        return float(text) * 1e3
    except ValueError:
        return parse_quantity(text, "N", key="--block-weight")


@click.command("hookload")
@click.argument("case", type=click.Path(dir_okay=False))
@click.option(
    "--measured",
    type=click.Path(dir_okay=False),
    help="Trip sheet CSV: 'depth [m], hookload [kN], mode' (pick-up, slack-off, rotating, "
    "drilling), optional 'speed [m/min]'.",
)
@click.option(
    "--mode",
    "default_mode",
    help="Mode of the points without one (pick-up, slack-off, rotating, drilling); needed "
    "when the sheet has no mode column.",
)
@click.option(
    "--block-weight",
    help="Added to every model hook load: a reading that includes the travelling block and "
    "top drive, e.g. 25kN (bare numbers are kN).",
)
@click.option(
    "--calibrate",
    is_flag=True,
    help="Fit one friction factor per direction to --measured and diagnose a disagreement "
    "(weight factor, hook-load offset, surge/swab drag, tool-joint contact).",
)
@click.option(
    "--points",
    type=click.IntRange(2, 10000),
    default=20,
    show_default=True,
    help="Bit depths of the table: over the measured depths, else TD/points to TD.",
)
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE", help=SET_OPTION_HELP)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def hookload(
    case: str,
    measured: str | None,
    default_mode: str | None,
    block_weight: str | None,
    calibrate: bool,
    points: int,
    sets: tuple[str, ...],
    as_json: bool,
) -> None:
    """Static soft-string hook load against depth: slack-off, pick-up, rotating, drilling."""
    import numpy as np

    from aotsim.case import load_case
    from aotsim.cli.common import apply_sets
    from aotsim.hookload.static import (
        FIELD_NAME,
        compare_measured,
        hookload_vs_depth,
        read_measured,
    )

    if calibrate and not measured:
        raise click.UsageError("--calibrate needs --measured")
    c = apply_sets(load_case(case, purpose="hookload"), sets)
    block = _block_weight(block_weight)
    cmp = (
        compare_measured(c, measured, default_mode=default_mode, block_weight=block)
        if (measured)
        else None
    )
    if cmp is not None:
        depths = np.linspace(float(np.min(cmp["depth"])), float(np.max(cmp["depth"])), points)
    else:
        td = c.well.total_depth
        depths = np.linspace(td / points, td, points)
    modes = [m for m, _ in _TABLE_MODES]
    table = hookload_vs_depth(c, depths, modes, block_weight=block)
    out: dict[str, Any] = {
        "case": c.name,
        "mu": c.friction.mu,
        "contact": c.friction.contact,
        "block_weight_N": block,
        "depth_m": table["depth"].tolist(),
    }
    for m in modes:
        out[f"{m}_N"] = table[m].tolist()
    out["measured"] = None
    if cmp is not None:
        out["measured"] = {
            "depth_m": list(map(float, cmp["depth"])),
            "mode": [FIELD_NAME[m] for m in cmp["mode"]],
            "measured_N": list(map(float, cmp["measured"])),
            "model_N": list(map(float, cmp["model"])),
            "error_pct": list(map(float, cmp["error_pct"])),
            "mean_error_pct": cmp["mean_error_pct"],
            "max_error_pct": cmp["max_error_pct"],
            "bias_pct": cmp["bias_pct"],
            "by_mode": cmp["by_mode"],
            "max_abs_error_pct": cmp["max_abs_error_pct"],
            "mean_abs_error_pct": cmp["mean_abs_error_pct"],
            "n": cmp["n"],
        }
    out["calibration"] = out["diagnosis"] = None
    if calibrate:
        from aotsim.hookload.calibrate import TripPoints, diagnose_trips
        from aotsim.hookload.calibrate import calibrate as fit_directions

        pts = TripPoints(c, read_measured(c, measured, default_mode), block_weight=block)
        out["calibration"] = fit_directions(pts)
        out["diagnosis"] = diagnose_trips(pts, out["calibration"])
    out = jsonable(out)
    if as_json:
        click.echo(json.dumps(out))
        return
    _print(out, c)


def _print(out: dict[str, Any], c: Any) -> None:
    click.echo(
        f"case {c.name}: mu = {out['mu']:g}, contact {out['contact']}"
        + (f", block weight {out['block_weight_N'] / 1e3:g} kN" if out["block_weight_N"] else "")
    )
    head = "".join(f"{w + ' [kN]':>16}" for _, w in _TABLE_MODES)
    click.echo(f"{'depth [m]':>10}{head}")
    for k, d in enumerate(out["depth_m"]):
        click.echo(
            f"{d:10.1f}" + "".join(f"{out[f'{m}_N'][k] / 1e3:16.1f}" for m, _ in _TABLE_MODES)
        )
    mm = out["measured"]
    if mm is not None:
        click.echo(
            f"measured: {mm['n']} points, mean error {mm['mean_error_pct']:.2f} %, max "
            f"{mm['max_error_pct']:.2f} %, bias {mm['bias_pct']:+.2f} % (model − measured)"
        )
        for mode, st in mm["by_mode"].items():
            click.echo(
                f"  {mode}: {st['n']} points, mean {st['mean_error_pct']:.2f} %, "
                f"bias {st['bias_pct']:+.2f} %"
            )
        click.echo(
            f"{'depth [m]':>10} {'mode':>10} {'measured [kN]':>14} {'model [kN]':>11} "
            f"{'error [%]':>10}"
        )
        for k, d in enumerate(mm["depth_m"]):
            click.echo(
                f"{d:10.1f} {mm['mode'][k]:>10} {mm['measured_N'][k] / 1e3:14.1f} "
                f"{mm['model_N'][k] / 1e3:11.1f} {mm['error_pct'][k]:+10.2f}"
            )
    if out["calibration"]:
        for direction, cal in out["calibration"].items():
            click.echo(
                f"calibrated {direction}: mu = {cal['mu']:.3f} ({cal['n']} points), mean error "
                f"{cal['mean_error_pct']:.2f} %, max {cal['max_error_pct']:.2f} %, bias "
                f"{cal['bias_pct']:+.2f} %"
            )
        dg = out["diagnosis"]
        for f in dg["findings"]:
            click.echo(f"  {f['effect']}: {f['evidence']}")
        click.echo(f"verdict: {dg['verdict']}")
