"""Rules shared by files and arrays: kind, required columns, rows, velocity, sign."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from aotfit.errors import LogFormatError
from aotfit.logs.names import _SIGN_TOL, _SIGNED, CANONICAL_COLUMNS, KINDS
from aotfit.logs.sign import velocity_noise, FLIP_ABOVE, decide, positive_work_share
from aotfit.logs.velocity import VelocityEstimate, estimate_velocity

if TYPE_CHECKING:
    from aotfit.logs.options import ReadOptions


def _unplaced_hint(unplaced: Sequence[str], canonical: str = "friction_force") -> str:
    """How to map header cells no known name placed (empty if there are none)."""
    if not unplaced:
        return ""
    return (
        "map them with --profile FILE (a rig profile, see datasets/profiles/README.md) or "
        f"--column CANONICAL=HEADER, e.g. --column {canonical}={unplaced[0]!r}"
    )


def _cells(unplaced: Sequence[str]) -> str:
    return ", ".join(repr(c) for c in unplaced)


def _infer_kind(names: set[str]) -> str | None:
    forces = {"friction_force", "friction_coefficient"} & names
    if "displacement" in names:
        return "shaker"
    if "time" in names and ({"position", "velocity"} & names) and forces:
        return "tribometer"
    if "time" not in names and "velocity" in names and "friction_coefficient" in names:
        return "curve"
    return None


def _resolve_kind(
    path: str,
    header_line: int | None,
    declared: str | None,
    requested: str | None,
    names: set[str],
    kind_line: int | None = None,
    unplaced: Sequence[str] = (),
) -> str:
    if requested is not None and requested not in KINDS:
        raise LogFormatError(
            f"{path}: unknown kind {requested!r}: expected one of {', '.join(KINDS)}"
        )
    if declared is not None and declared not in KINDS:
        raise LogFormatError(
            f"{path}: unknown kind {declared!r}: expected one of {', '.join(KINDS)}"
        )
    if declared and requested and declared != requested:
        at = f"{path}:{kind_line}" if kind_line else path
        raise LogFormatError(
            f"{at}: conflicting kind: the log says {declared!r}, the caller asked for {requested!r}"
        )
    inferred = _infer_kind(names)
    chosen = requested or declared
    at = f"{path}:{header_line}" if header_line else path
    listed = ", ".join(sorted(names)) or "none"
    if chosen is None:
        if inferred is None:
            raise LogFormatError(
                f"{at}: cannot infer the kind from columns ({listed}): expected "
                "a '# kind: tribometer|shaker|curve' line"
                + (
                    f"; columns {_cells(unplaced)} have no known name: " + _unplaced_hint(unplaced)
                    if unplaced
                    else ""
                )
            )
        return inferred
    if inferred is not None and inferred != chosen:
        raise LogFormatError(
            f"{at}: conflicting kind: kind is {chosen!r} but the columns "
            f"({listed}) look like a {inferred} log"
        )
    return chosen


def _check_required(
    path: str,
    header_line: int | None,
    kind: str,
    names: list[str],
    meta: Mapping[str, Any],
    unplaced: Sequence[str] = (),
) -> None:
    """Refuse a log without the columns its kind needs (a normal force is never required)."""
    have = set(names)
    need: list[tuple[str, ...]] = {
        "tribometer": [
            ("time",),
            ("velocity", "position"),
            ("friction_force", "friction_coefficient"),
        ],
        "shaker": [("time",), ("displacement",), ("friction_force", "friction_coefficient")],
        "curve": [("velocity",), ("friction_coefficient",)],
    }[kind]
    at = f"{path}:{header_line}" if header_line else path
    for options in need:
        if not have.intersection(options):
            wanted = " or ".join(f"'{o}'" for o in options)
            if unplaced:
                placed = [n for n in names if n in CANONICAL_COLUMNS]
                raise LogFormatError(
                    f"{at}: could not place columns {_cells(unplaced)} (no known name), and "
                    f"without them the {kind} log has no {wanted} column (placed: "
                    f"{', '.join(placed) or 'none'}); " + _unplaced_hint(unplaced, options[0])
                )
            raise LogFormatError(
                f"{at}: {kind} log is missing required column {wanted}; "
                f"columns present: {', '.join(names) or 'none'}"
            )


def _velocity_reverses(v: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Masks of clearly forward and clearly backward samples, or None if `v` keeps its sign."""
    tol = _SIGN_TOL * float(np.max(np.abs(v))) if v.size else 0.0
    forward, backward = v > tol, v < -tol
    return (forward, backward) if tol > 0 and forward.any() and backward.any() else None


def _looks_unsigned(values: np.ndarray, v: np.ndarray) -> bool:
    """True if `values` keep one sign although `v` reverses.

    "Keeps one sign" means: no sample of the other sign at all, or the median
    over clearly forward samples has the same sign as the median over clearly
    backward ones (an unsigned magnitude with a little offset noise).
    """
    masks = _velocity_reverses(v)
    if masks is None or not np.any(values):
        return False
    if np.all(values >= 0) or np.all(values <= 0):
        return True
    return float(np.median(values[masks[0]])) * float(np.median(values[masks[1]])) > 0


def _window_samples(options: ReadOptions, t: np.ndarray) -> int | None:
    """``--velocity-window`` in samples (a time divided by the median step), or None."""
    window = options.velocity_window
    if window is None:
        return None
    count, seconds = window
    if seconds is not None:
        return max(3, int(round(seconds / float(np.median(np.diff(t))))))
    return count


def _noise_warning(source: str, e: VelocityEstimate) -> str:
    return (
        f"the position noise sets the velocity resolution: {source} noise "
        f"{e.position_noise:.3g} m, velocity by a quadratic over {e.window} samples "
        f"({e.window_s:.3g} s), resolution {e.resolution:.3g} m/s against a typical speed of "
        f"{e.typical_speed:.3g} m/s (--velocity-window sets the window)"
    )


def _measured_velocity(v: np.ndarray) -> dict[str, Any]:
    """A measured velocity: one direction when it reverses only within 3 σ_v of zero."""
    sigma = velocity_noise(v)
    main = 1.0 if np.sum(v) >= 0 else -1.0
    back = main * v < -3.0 * sigma
    return {
        "source": "column",
        "noise_m_s": sigma,
        "reversing_share": float(np.mean(back)) if v.size else 0.0,
        "one_direction": not back.any(),
    }


def _reversal_cause(velocity: Mapping[str, Any]) -> str:
    """Why the reader thinks the velocity reverses, in words."""
    if velocity["source"] == "derived":
        return (
            f"the {velocity['column']} moves back {velocity['reversals']} times by more than "
            f"max(10 x its noise {velocity['position_noise_m']:.3g} m, 1 % of its range)"
        )
    return (
        f"the velocity column is below -3 x its noise ({velocity['noise_m_s']:.3g} m/s) "
        f"against its main direction in {100 * velocity['reversing_share']:.1f} % of the samples"
    )


def _finish(
    path: str,
    kind: str,
    columns: dict[str, np.ndarray],
    meta: dict[str, Any],
    sha: str,
    units: dict[str, str],
    where: Callable[[int], str],
    cell: Callable[[int, int], str] | None,
    options: ReadOptions,
    headers: Mapping[str, str],
) -> dict[str, Any]:
    """Apply the row rules shared by files and arrays, derive velocity, apply the sign rule.

    `where(row)` names a row in messages (``path:LINE`` or ``path: row N``);
    `cell(row, col)` returns the text of a cell when there is a file; `headers`
    maps each canonical column to the header it was read from. Returns the
    fields of a :class:`~aotfit.logs.log.Log` (see ``Log._from_fields``).
    """
    unsigned_force, drop_nan = options.unsigned_force, options.drop_nan
    names = list(columns)
    table = np.column_stack([columns[n] for n in names]) if names else np.empty((0, 0))
    nan_rows, nan_cols = np.nonzero(np.isnan(table))
    dropped = 0
    if nan_rows.size and not drop_nan:
        r, c = nan_rows[0], nan_cols[0]
        got = cell(r, c) if cell else "nan"
        raise LogFormatError(
            f"{where(r)}: column '{names[c]}': expected a number, got missing "
            f"value {got!r}; pass drop_nan=True (--drop-nan) to drop such rows"
        )
    if nan_rows.size:
        keep = ~np.isnan(table).any(axis=1)
        dropped = int((~keep).sum())
        kept_index = np.flatnonzero(keep)
        base_where = where
        where = lambda row: base_where(int(kept_index[row]))  # noqa: E731
        columns = {n: columns[n][keep] for n in names}
    n_rows = len(next(iter(columns.values()))) if columns else 0
    if n_rows < 3:
        extra = f" after dropping {dropped} with missing values" if dropped else ""
        raise LogFormatError(f"{path}: expected at least 3 data rows, got {n_rows}{extra}")
    bad = [n for n in names if not np.all(np.isfinite(columns[n]))]
    if bad:
        row = int(np.flatnonzero(~np.isfinite(columns[bad[0]]))[0])
        raise LogFormatError(f"{where(row)}: column '{bad[0]}': expected a finite number")
    if "time" in columns:
        step = np.diff(columns["time"])
        back = np.flatnonzero(~(step > 0))
        if back.size:
            r = int(back[0]) + 1
            t = columns["time"]
            raise LogFormatError(
                f"{where(r)}: column 'time': expected strictly increasing time, "
                f"got {t[r]:.10g} s after {t[r - 1]:.10g} s"
            )
    warnings: list[str] = []
    derived = "velocity" not in columns
    if derived:
        source = "position" if "position" in columns else "displacement"
        estimate = estimate_velocity(
            columns["time"], columns[source], _window_samples(options, columns["time"])
        )
        if not np.all(np.isfinite(estimate.v)):
            raise LogFormatError(
                f"{path}: column '{source}': velocity derived from it is not "
                "finite (values out of range)"
            )
        columns["velocity"] = estimate.v
        units = {**units, "velocity": "m/s"}
        velocity = {**estimate.to_dict(), "column": source}
        if estimate.noise_limited:
            warnings.append(_noise_warning(source, estimate))
    else:
        velocity = _measured_velocity(columns["velocity"])
    v = columns["velocity"]
    for name in _SIGNED:
        if name not in columns:
            continue
        if unsigned_force:
            columns[name] = np.abs(columns[name]) * np.sign(v)
        elif not velocity["one_direction"] and _looks_unsigned(columns[name], v):
            raise LogFormatError(
                f"{path}: column '{name}': expected a force signed like the sliding velocity, but "
                f"it never changes sign while the velocity does ({_reversal_cause(velocity)}); "
                "if the log records magnitudes, pass unsigned_force=True (--unsigned-force) to "
                "take the sign from the velocity"
            )
    sign = _apply_sign(kind, columns, options.sign_mode, warnings)
    meta, normal = _normal_force(columns, meta, options, warnings)
    for array in columns.values():
        array.flags.writeable = False
    profile = options.profile
    provenance = {
        "profile": None if profile is None else {"path": profile.path, "name": profile.name},
        "columns": {n: headers.get(n, n) for n in columns if n != "velocity" or not derived},
        "sign": sign,
        "normal_force": normal,
        "velocity": velocity,
    }
    return {
        "path": path,
        "kind": kind,
        "meta": meta,
        "columns": columns,
        "sha256": sha,
        "units": units,
        "velocity_derived": derived,
        "dropped_rows": dropped,
        "provenance": provenance,
        "warnings": tuple(warnings),
    }


def _apply_sign(
    kind: str, columns: dict[str, np.ndarray], mode: str, warnings: list[str]
) -> dict[str, Any]:
    """Measure the positive-work share, flip the signed columns if the rule says so."""
    name = "friction_force" if "friction_force" in columns else "friction_coefficient"
    raw = positive_work_share(columns["velocity"], columns[name], time_series=kind != "curve")
    share = None if raw is None else round(raw, 3)
    flipped, ambiguous = decide(mode, raw)
    if flipped:
        for signed in _SIGNED:
            if signed in columns:
                columns[signed] = -columns[signed]
    pct = "?" if raw is None else f"{100 * raw:.0f} %"
    if flipped and mode == "auto":
        warnings.append(
            f"friction sign flipped: the friction did positive work on the specimen in {pct} "
            "of the sliding power (--force-sign as-is keeps it)"
        )
    elif flipped:
        warnings.append(
            f"friction sign flipped as asked (force_sign 'flip'; share as recorded {pct})"
        )
    elif ambiguous:
        warnings.append(
            f"friction sign ambiguous: the friction did positive work on the specimen in {pct} "
            "of the sliding power; kept as recorded (check it; --force-sign flip flips it)"
        )
    elif mode == "as-is" and raw is not None and raw > FLIP_ABOVE:
        warnings.append(
            f"friction sign kept as recorded (--force-sign as-is) although the friction does "
            f"positive work on the specimen in {pct} of the sliding power"
        )
    return {
        "mode": mode,
        "flipped": flipped,
        "positive_work_share": share,
        "ambiguous": ambiguous,
        "column": name,
    }


def _normal_force(
    columns: Mapping[str, np.ndarray],
    meta: dict[str, Any],
    options: ReadOptions,
    warnings: list[str],
) -> tuple[dict[str, Any], dict[str, Any]]:
    """The normal force's source: a column, metadata (the log's, else the profile's), the option."""
    meta = dict(meta)
    from_profile = False
    if options.profile is not None:
        for key, value in options.profile.meta.items():
            if key not in meta:
                meta[key] = value
                from_profile = from_profile or key == "normal_load"
    load = options.normal_load
    if "normal_force" in columns:
        if load is not None:
            warnings.append(f"--normal-load {load:g} N ignored: the log has a normal_force column")
        mean = float(np.mean(columns["normal_force"]))
        return meta, {"source": "column", "value_N": mean}
    if load is not None:
        old = meta.get("normal_load")
        if isinstance(old, float) and old != load:
            warnings.append(f"--normal-load {load:g} N replaces the log's normal_load {old:g} N")
        meta["normal_load"] = load
        return meta, {"source": "option", "value_N": load}
    if isinstance(meta.get("normal_load"), float):
        found = {"source": "metadata", "value_N": meta["normal_load"]}
        return meta, found | ({"from": "profile"} if from_profile else {})
    return meta, {"source": "none", "value_N": None}
