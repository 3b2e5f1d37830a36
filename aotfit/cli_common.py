"""What the aotfit commands share: the log options, reading logs, naming the database."""

from __future__ import annotations

import functools

import click


def log_options(f):
    """Options shared by every command that reads logs.

    The command receives them as one keyword argument ``log_opts``, an
    :class:`aotfit.logs.ReadOptions` (``--terms`` stays ``terms_file``); a bad
    profile or option fails here, as one line and exit code 2.
    """

    @functools.wraps(f)
    def wrapper(*args, **kwargs):
        from aotfit.logs import ReadOptions

        kwargs["log_opts"] = ReadOptions(
            profile=kwargs.pop("profile"),
            columns=kwargs.pop("columns"),
            force_sign=kwargs.pop("force_sign"),
            normal_load=kwargs.pop("normal_load"),
            unsigned_force=kwargs.pop("unsigned_force"),
            drop_nan=kwargs.pop("drop_nan"),
            velocity_window=kwargs.pop("velocity_window"),
        )
        return f(*args, **kwargs)

    g = wrapper
    g = click.option(
        "--velocity-window",
        metavar="N|TIME",
        help="Window of the velocity derived from position: a sample count (31) or a time "
        "with its unit ('2 s'), replacing the rule of docs/log-format.md (noise and strokes).",
    )(g)
    g = click.option(
        "--drop-nan",
        is_flag=True,
        help="Drop rows with missing values instead of refusing the log.",
    )(g)
    g = click.option(
        "--unsigned-force",
        is_flag=True,
        help="The force column holds magnitudes: take its sign from the velocity.",
    )(g)
    g = click.option(
        "--normal-load",
        metavar="VALUE",
        help="A known constant normal force with its unit, e.g. '5 N', for logs without a "
        "normal_force column (it replaces the log's normal_load metadata).",
    )(g)
    g = click.option(
        "--force-sign",
        type=click.Choice(["auto", "as-is", "flip"]),
        default=None,
        help="Sign of the friction force: 'auto' flips logs whose friction does positive work "
        "on the specimen over most of the sliding power (see docs/log-format.md). "
        "[default: the profile's, else auto]",
    )(g)
    g = click.option(
        "--column",
        "columns",
        multiple=True,
        metavar="CANONICAL=HEADER",
        help="Place a header cell on a canonical column, e.g. --column friction_force='Fx (N)'; "
        "repeatable, wins over the profile.",
    )(g)
    g = click.option(
        "--profile",
        type=click.Path(dir_okay=False),
        help="Rig profile (TOML: kind, sign, [columns], [units], [meta]) mapping a vendor "
        "export onto the log format; see datasets/profiles/README.md.",
    )(g)
    g = click.option(
        "--terms",
        "terms_file",
        type=click.Path(dir_okay=False),
        help=(
            "Python file defining extra friction terms (see docs/models.md); "
            "diagnose considers them."
        ),
    )(g)
    return g


def bound_option(f):
    """``--bound NAME=LOW:HIGH`` (repeatable), for every command that fits; the command
    receives the texts as ``bound_texts`` and turns them into bounds with
    :func:`fit_bounds` once the logs are read."""
    return click.option(
        "--bound",
        "bound_texts",
        multiple=True,
        metavar="NAME=LOW:HIGH",
        help="Bounds of a fitted parameter, replacing its own (aotfit models), e.g. "
        "--bound mu_c=0.001:4 for an elastomer; units allowed (v_s=0.01mm/s:50mm/s); "
        "repeatable, wins over the profile's [bounds].",
    )(f)


def fit_bounds(bound_texts, log_opts, logs):
    """The user bounds of a fit: the profile's ``[bounds]``, then ``--bound`` (which wins),
    in the units of the logs' fit target (:mod:`aotfit.identify.bounds`)."""
    from aotfit.data import target_of
    from aotfit.identify.bounds import parse_bound

    target = target_of(logs[0]) if logs else "force"
    out = {}
    profile = getattr(log_opts, "profile", None)
    for name, value in profile.bounds.items() if profile is not None else ():
        where = f"{profile.path}: key 'bounds.{name}'"
        key, lo, hi = parse_bound(f"{name}={value}", target, where=where)
        out[key] = (lo, hi)
    for text in bound_texts:
        key, lo, hi = parse_bound(text, target)
        out[key] = (lo, hi)
    return out


def read_inputs(paths, terms_file, log_opts):
    """Register user terms, then read the logs (the order matters for specs naming them).

    `log_opts` is the :class:`aotfit.logs.ReadOptions` that :func:`log_options` built.
    """
    from aotfit.logs import read_logs
    from aotfit.models import load_user_terms

    if terms_file:
        load_user_terms(terms_file)
    return read_logs(list(paths), log_opts)


def log_warnings(logs):
    """``path: sentence`` for every warning the reader recorded on the logs."""
    return [f"{lg.path}: {w}" for lg in logs for w in lg.warnings]


def log_descriptions(logs):
    """The database's description of each log read (with its metadata as plain JSON)."""
    from aotfit.jsonout import jsonable

    return [lg.describe() | {"meta": jsonable(dict(lg.meta))} for lg in logs]


def db_label(db_path) -> str:
    """How output names a ``--db`` value: the URL without its password, or the path."""
    from aotfit.db.target import redact

    return redact(str(db_path))
