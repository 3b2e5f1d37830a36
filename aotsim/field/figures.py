"""Figures of the field answer, drawn on a given matplotlib Axes: the ΔWOB table's bars with
interval and band, a sweep's heat map or lines. The HTML report, the PNGs of ``--plots``
and the results' ``.plot()`` in a notebook all draw with these functions."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from aotsim.field.names import FLUIDS, ROCKS, STEELS

if TYPE_CHECKING:
    from aotsim.field.combos import WobTable
    from aotsim.field.sweep import SweepResult, Vary

__all__ = ["axis_label", "display", "draw_sweep", "draw_wob_table", "plot_sweep", "plot_wob_table"]

#: how a swept key is shown: (factor from SI, unit) for the keys engineers sweep, else by
#: the SI unit's dimension (a force in kN, a rate in Hz, a speed in m/h …)
_DISPLAY_KEYS: dict[str, tuple[float, str]] = {
    "oscillator.force_amplitude": (1e-3, "kN"),
    "oscillator.frequency": (1.0, "Hz"),
    "oscillator.distance_from_bit": (1.0, "m"),
    "oscillator.stiffness": (1e-6, "kN/mm"),
    "oscillator.tool_mass": (1.0, "kg"),
    "oscillator.damping": (1e-3, "kN·s/m"),
    "operation.rop": (3600.0, "m/h"),
    "operation.wob": (1e-3, "kN"),
    "pump.flow_rate": (6e4, "L/min"),
    "fluid.density": (1e-3, "g/cm³"),
    "fluid.viscosity": (1e3, "cP"),
}
_DISPLAY_UNITS: dict[str, tuple[float, str]] = {
    "kilogram * meter / second ** 2": (1e-3, "kN"),
    "1 / second": (1.0, "Hz"),
    "meter": (1.0, "m"),
    "meter / second": (3600.0, "m/h"),
    "kilogram / second ** 2": (1e-6, "kN/mm"),
    "kilogram": (1.0, "kg"),
    "second": (1.0, "s"),
    "meter ** 3 / second": (6e4, "L/min"),
    "kilogram / meter ** 3": (1e-3, "g/cm³"),
}


def display(v: Vary) -> tuple[float, str]:
    """(factor from SI, unit) to show a swept key's values in engineering units."""
    if v.key in _DISPLAY_KEYS:
        return _DISPLAY_KEYS[v.key]
    return _DISPLAY_UNITS.get(v.unit, (1.0, v.unit))


def axis_label(v: Vary) -> str:
    """``force amplitude [kN]``: the key's last part in words, with a display unit."""
    _, unit = display(v)
    name = v.key.rsplit(".", 1)[-1].replace("_", " ")
    return f"{name} [{unit}]" if unit else name


def _edges(v: Sequence[float]) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    if len(v) == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5]) if v[0] == 0 else v[0] * np.array([0.95, 1.05])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def draw_sweep(result: SweepResult, combo: str, ax: Any) -> Any:
    """ΔWOB of one combination of a sweep on ``ax``: a heat map over two swept keys, else a
    line over the first key with one line per value of the others. Returns ``ax``."""
    keys = [v.key for v in result.varies]
    rows = [r for r in result.rows if r["combo"] == combo]
    fig = ax.figure
    fx = display(result.varies[0])[0]
    if len(keys) == 2:
        fy = display(result.varies[1])[0]
        xs = sorted({r[keys[0]] for r in rows})
        ys = sorted({r[keys[1]] for r in rows})
        z = np.full((len(ys), len(xs)), np.nan)
        for r in rows:
            z[ys.index(r[keys[1]]), xs.index(r[keys[0]])] = (r["delta_wob_N"] or math.nan) / 1e3
        im = ax.pcolormesh(fx * _edges(xs), fy * _edges(ys), z, shading="flat", cmap="viridis")
        fig.colorbar(im, ax=ax, label="ΔWOB [kN]")
        ax.set_xlabel(axis_label(result.varies[0]))
        ax.set_ylabel(axis_label(result.varies[1]))
    else:
        k0 = keys[0]
        others = keys[1:]
        groups: dict[tuple, list] = {}
        for r in rows:
            groups.setdefault(tuple(r[k] for k in others), []).append(r)
        for gk, g in groups.items():
            g = sorted(g, key=lambda r: r[k0])
            lbl = (
                ", ".join(
                    f"{k.split('.')[-1].replace('_', ' ')} = {val * display(vv)[0]:g} "
                    f"{display(vv)[1]}"
                    for k, val, vv in zip(others, gk, result.varies[1:])
                )
                or None
            )
            ax.plot(
                [fx * r[k0] for r in g],
                [(r["delta_wob_N"] or math.nan) / 1e3 for r in g],
                "o-",
                label=lbl,
            )
        ax.set_xlabel(axis_label(result.varies[0]))
        ax.set_ylabel("ΔWOB [kN]")
        if others:
            ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    ax.set_title(f"{result.case}: {combo}")
    return ax


def plot_sweep(result: SweepResult, out_dir: str | Path) -> list[Path]:
    """One PNG per combination of a sweep (:func:`draw_sweep`) in ``out_dir``; their paths."""
    from matplotlib.figure import Figure

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for combo in dict.fromkeys(r["combo"] for r in result.rows):
        fig = Figure(figsize=(6.4, 4.6))
        draw_sweep(result, combo, fig.add_subplot())
        fig.tight_layout()
        p = out_dir / f"sweep_{combo.replace('/', '_')}.png"
        fig.savefig(p, dpi=110)
        paths.append(p)
    return paths


def draw_wob_table(table: WobTable, ax: Any) -> Any:
    """Bars of ΔWOB grouped by fluid and rock, one per steel, with the 90 % interval and the
    model-form band (dotted); ``!`` marks flagged rows. Draws on ``ax``, returns it."""
    groups = [(f, r) for f in FLUIDS for r in ROCKS]
    band_labelled = False
    width = 0.38
    for k, steel in enumerate(STEELS):
        placed = []  # (x, row) of this steel's bars
        for g, (f, r) in enumerate(groups):
            row = next((x for x in table.rows if x.combo == f"{steel}/{f}/{r}"), None)
            if row is not None:
                placed.append((g + (k - 0.5) * width, row))
        if not placed:
            continue
        xs = [x for x, _ in placed]
        ys = [row.delta_wob_N / 1e3 for _, row in placed]
        err = [[], []]
        for _, row in placed:
            lo = row.delta_wob_lo_N if row.delta_wob_lo_N is not None else row.delta_wob_N
            hi = row.delta_wob_hi_N if row.delta_wob_hi_N is not None else row.delta_wob_N
            err[0].append(max(row.delta_wob_N - lo, 0) / 1e3)
            err[1].append(max(hi - row.delta_wob_N, 0) / 1e3)
        bars = ax.bar(xs, ys, width, yerr=err, capsize=3, label=steel)
        colour = bars.patches[0].get_facecolor()
        for x, row in placed:
            y = row.delta_wob_N / 1e3
            if row.band is not None:  # the model-form band, apart from the interval
                lo, hi = row.band["low_N"] / 1e3, row.band["high_N"] / 1e3
                eb = ax.errorbar(
                    x + 0.3 * width,
                    y,
                    yerr=[[max(y - lo, 0)], [max(hi - y, 0)]],
                    fmt="none",
                    ecolor="0.25",
                    elinewidth=1.2,
                    capsize=5,
                    label=None if band_labelled else "model-form band",
                )
                eb[-1][0].set_linestyle(":")
                band_labelled = True
            if row.flags:
                ax.annotate("!", (x, y), ha="center", va="bottom", color=colour, weight="bold")
    ax.set_xticks(range(len(groups)), [f"{f}\n{r}" for f, r in groups])
    ax.set_ylabel("ΔWOB [kN]")
    ax.set_title(
        f"{table.case}: weight-on-bit increase per combination\n"
        "bars: 90 % parameter interval; dotted: model-form band; !: flagged parameters",
        fontsize=9,
    )
    ax.legend()
    ax.grid(axis="y", alpha=0.3)
    return ax


def plot_wob_table(table: WobTable, path: str | Path) -> None:
    """:func:`draw_wob_table` on a new figure, written to ``path`` (PNG, the HTML report's)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.5, 4.2))
    draw_wob_table(table, fig.add_subplot())
    fig.tight_layout()
    fig.savefig(path, dpi=110)
