"""``aotsim`` command line: ``run`` (dynamic ΔWOB simulation); ``hookload``, ``wob``, ``sweep``.

Thin by design: every command parses its options, calls the library and prints.
Heavy modules (numpy, numba, pint, matplotlib) are imported inside the commands
so ``aotsim --help`` starts fast. Bad input (case file, parameter file, unstable
step, blow-up) prints one line ``aotsim: error: ...`` on stderr and exits with
code 2, without a traceback. ``--json`` prints exactly one JSON object on stdout
and nothing else; the progress bar appears only on a terminal and never with
``--json``.

The commands live beside this module: :mod:`aotsim.cli.field` (``wob``, ``sweep``),
:mod:`aotsim.cli.hookload` (``hookload``) and the options they share in
:mod:`aotsim.cli.common`.
"""

from __future__ import annotations

import json
import sys

import click

from aotfit.jsonout import jsonable
from aotsim.cli.common import INDEX_CHOICES, INDEX_OPTION_HELP, SET_OPTION_HELP

EXIT_BAD_INPUT = 2


class _Group(click.Group):
    """Click group that turns every input error into one stderr line and exit code 2."""

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        try:
            rv = super().main(
                args=args,
                prog_name=prog_name,
                complete_var=complete_var,
                standalone_mode=False,
                **extra,
            )
        except click.exceptions.Exit as exc:
            sys.exit(exc.exit_code)
        except click.exceptions.Abort:
            click.echo("aotsim: aborted", err=True)
            sys.exit(1)
        except click.UsageError as exc:
            _fail(exc.format_message())
        except click.ClickException as exc:
            _fail(exc.format_message())
        except Exception as exc:  # library errors: one line, no traceback
            if _is_input_error(exc):
                _fail(str(exc))
            raise
        sys.exit(rv if isinstance(rv, int) else 0)


def _is_input_error(exc: Exception) -> bool:
    from aotsim.errors import CaseError, SimulationError, UnstableStepError

    names = {c.__name__ for c in type(exc).__mro__}
    return (
        isinstance(exc, (CaseError, UnstableStepError, SimulationError, OSError, ValueError))
        or "DatabaseError" in names
    )


def _fail(msg: str) -> None:
    click.echo("aotsim: error: " + " ".join(str(msg).split()), err=True)
    sys.exit(EXIT_BAD_INPUT)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="aotkit", prog_name="aotsim")
def main() -> None:
    """Axial drill-string simulation with a hydraulic oscillator (aotkit)."""


def _load_params(params: str | None, db: str | None, combo: str | None):
    """Wall friction from --params or --db/--combo; None → the case's [friction]."""
    from aotsim.cli.common import load_law

    return load_law(params, db, combo)[0]


@main.command()
@click.argument("case", type=click.Path(dir_okay=False))
@click.option("--params", type=click.Path(dir_okay=False), help="Parameter-set JSON file.")
@click.option(
    "--db",
    help="aotfit parameter database: a file, sqlite:///PATH or postgresql://USER@HOST:PORT/DBNAME.",
)
@click.option("--combo", help="Combination STEEL/FLUID/ROCK to take from --params/--db.")
@click.option(
    "--mode",
    type=click.Choice(["displacement", "force"]),
    default="displacement",
    show_default=True,
    help="displacement: hook at ROP; force: hook load held.",
)
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE", help=SET_OPTION_HELP)
@click.option("--index", type=click.Choice(INDEX_CHOICES), help=INDEX_OPTION_HELP)
@click.option(
    "--band/--no-band",
    default=True,
    show_default=True,
    help="Model-form band: the excitation reading, extrapolated terms, competing fits, "
    "undetected terms at their detection limit, the tool spring (when assumed) and tool "
    "placement ±100 m, each run on a 2 m grid.",
)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@click.option("--plots", type=click.Path(file_okay=False), help="Write PNG plots here.")
def run(
    case: str,
    params: str | None,
    db: str | None,
    combo: str | None,
    mode: str,
    sets: tuple[str, ...],
    index: str | None,
    band: bool,
    as_json: bool,
    plots: str | None,
) -> None:
    """Simulate CASE with the oscillator on and report ΔWOB with its model-form band."""
    from aotsim.field.answer import field_notes, flags_for, plan_notes
    from aotsim.case import load_case
    from aotsim.cli.common import apply_index, apply_sets, load_law, run_band
    from aotsim.field.flags import wall_speed
    from aotsim.case.friction import from_case_friction
    from aotsim.solver import SolverOptions, problem_from_case, simulate
    from aotsim.solver.wob import build_result

    c = apply_index(apply_sets(load_case(case), sets), index)
    wf, pset, competing, undetected = load_law(params, db, combo)
    if pset is not None and pset.get("fluid"):
        c = c.for_fluid(pset["fluid"])
    pb = problem_from_case(c, wf, SolverOptions(mode=mode))
    bar = None
    if not as_json and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=pb.n_steps, unit="step", desc="aotsim", file=sys.stderr)

    def advance(k: int) -> None:
        # the steady rule may run past the planned steps: grow the bar's total
        if bar.n + k > bar.total:
            bar.total = bar.n + k + max(k, pb.n_steps // 4)
            bar.refresh()
        bar.update(k)

    try:
        state, elapsed = simulate(pb, progress=advance if bar is not None else None)
    finally:
        if bar is not None:
            bar.close()
    res = build_result(pb, state, elapsed)
    if plots:
        res.save_plots(plots)
    law = wf if wf is not None else from_case_friction(c.friction)
    flags = flags_for(pset, law, wall_speed(res))
    notes = list(res.notes) + field_notes(flags)
    out = res.to_dict()
    out["fitted_range"] = flags["fitted_range"].to_dict()
    out["extrapolated"] = flags["extrapolated"]
    out["unidentified"] = flags["unidentified"]
    out["band"] = None
    if band:
        out["band"], more = run_band(
            c, law, res.delta_wob, flags, competing, {"mode": mode}, undetected
        )
        notes += more + plan_notes(pset, flags, out["band"], wall_speed(res))
    out["notes"] = notes
    out = jsonable(out)
    if as_json:
        click.echo(json.dumps(out))
        return
    click.echo(
        f"case {c.name}: {out['nodes']} nodes, {out['steps']} steps of "
        f"{out['dt_s']:.4g} s ({out['simulated_s']:.3g} s simulated in "
        f"{out['elapsed_s']:.2f} s, {1e9 / out['node_updates_per_s']:.2f} ns/node-update)"
    )
    click.echo(f"friction {out['friction_model']} from {out['params_source']}, mode {mode}")
    other = "static_to_dynamic" if out["index"] == "net" else "net"
    click.echo(
        f"ΔWOB = {out['delta_wob_N'] / 1e3:.2f} kN ({out['index']}; {other} "
        f"{out['indices'][other + '_N'] / 1e3:.2f} kN) over a vibration length of "
        f"{out['vibration_length_m']:.0f} m"
    )
    click.echo(
        f"hook load {out['hookload_pre_N'] / 1e3:.1f} → {out['hookload_avg_N'] / 1e3:.1f} kN, "
        f"WOB {out['wob_N'] / 1e3:.1f} kN, wall friction {out['friction_pre_N'] / 1e3:.1f}"
        f" → {out['friction_avg_N'] / 1e3:.1f} kN"
    )
    if out.get("delta_wob_simulated_N") is not None:
        click.echo(f"simulated WOB increase {out['delta_wob_simulated_N'] / 1e3:.2f} kN")
    if out["band"] is not None:
        b = out["band"]
        click.echo(
            f"model-form band {b['low_N'] / 1e3:.2f} … {b['high_N'] / 1e3:.2f} kN ({b['method']}):"
        )
        for k in b["cases"]:
            v = k["delta_wob_N"]
            click.echo(f"  {k['name']}: " + ("did not run" if v is None else f"{v / 1e3:.2f} kN"))
    for n in notes:
        click.echo(f"note: {n}")


def _add_field_commands() -> None:
    """``wob`` and ``sweep`` live in :mod:`aotsim.cli.field` (ΔWOB per combination, sweeps),
    ``hookload`` in :mod:`aotsim.cli.hookload` (static hook loads, trip calibration)."""
    from aotsim.cli.field import COMMANDS
    from aotsim.cli.hookload import hookload

    for cmd in (*COMMANDS, hookload):
        main.add_command(cmd)


_add_field_commands()
