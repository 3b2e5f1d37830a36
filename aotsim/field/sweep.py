"""Parameter sweeps of a case (tool force, frequency, placement ...) on Dask distributed.

A sweep is a grid of case overrides (``--vary KEY=START:STOP:N``, several
``--vary`` make the Cartesian product) run for one or more friction parameter
sets. Points run on a Dask ``LocalCluster`` of worker *processes* (default) or
on a cluster given by its scheduler address; ``scheduler="threads"`` runs them
on a pool of ``workers`` threads in this process; ``workers=0`` runs them
serially in this process (where runs go: :mod:`aotsim.field.runner`, whose names
this module re-exports). Every finished point is appended to the CSV file at once (a
crash loses only the points that were running) and ``resume=True`` skips the
points already in the file. The solver is deterministic, so a point gives the
same numbers wherever it runs.
"""

from __future__ import annotations

import csv
import itertools
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from aotsim.errors import CaseError
from aotsim.field.figures import plot_sweep
from aotsim.field.runner import RESULT_FIELDS, Task, execute, run_point, run_task

__all__ = [
    "RESULT_FIELDS",
    "Task",
    "Vary",
    "SweepResult",
    "execute",
    "grid",
    "parse_vary",
    "plot_sweep",
    "run_point",
    "run_task",
    "sweep",
]


@dataclass(frozen=True)
class Vary:
    """One swept case key and its values (SI numbers, as the case file takes them)."""

    key: str
    values: tuple[float, ...]
    unit: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {"key": self.key, "values": list(self.values), "unit": self.unit}


def parse_vary(text: str) -> Vary:
    """Parse ``KEY=START:STOP:N`` (N values, ends included) or ``KEY=A,B,C``.

    Values take pint units (``10kN:50kN:5``, ``100m:2000m:20``); they are
    converted to SI base units, so ``8Hz`` becomes 8 (1/s) and ``5deg`` radians.

    >>> parse_vary("oscillator.frequency=8Hz:24Hz:3").values
    (8.0, 16.0, 24.0)
    """
    from aotsim.units import ureg

    if "=" not in text:
        raise CaseError(f"expected KEY=START:STOP:N or KEY=A,B,C, got {text!r}", key="--vary")
    key, _, spec = text.partition("=")
    key = key.strip()
    reg = ureg()

    def q(s: str):
        try:
            v = reg.Quantity(s.strip())
        except Exception as exc:  # pint raises many types for bad strings
            raise CaseError(f"cannot read {s!r} as a quantity ({exc})", key=key) from None
        v = v.to_base_units()
        return float(v.magnitude), str(v.units)

    if ":" in spec:
        parts = spec.split(":")
        if len(parts) != 3:
            raise CaseError(f"expected START:STOP:N, got {spec!r}", key=key)
        (a, ua), (b, ub) = q(parts[0]), q(parts[1])
        if ua != ub:
            raise CaseError(f"start and stop have different units ({ua} vs {ub})", key=key)
        try:
            n = int(parts[2])
        except ValueError:
            raise CaseError(f"expected an integer count, got {parts[2]!r}", key=key) from None
        if n < 1:
            raise CaseError("the count must be at least 1", key=key)
        vals = tuple(float(x) for x in np.linspace(a, b, n))
        unit = ua
    else:
        pairs = [q(s) for s in spec.split(",") if s.strip()]
        if not pairs:
            raise CaseError("no values", key=key)
        if len({u for _, u in pairs}) > 1:
            raise CaseError("values have different units", key=key)
        vals, unit = tuple(v for v, _ in pairs), pairs[0][1]
    return Vary(key, vals, "" if unit == "dimensionless" else unit)


def grid(varies: Sequence[Vary]) -> list[dict[str, float]]:
    """Cartesian product of the swept values, as a list of ``{key: value}`` points."""
    keys = [v.key for v in varies]
    if len(set(keys)) != len(keys):
        raise CaseError("a key is varied twice", key=",".join(keys))
    return [dict(zip(keys, combo)) for combo in itertools.product(*(v.values for v in varies))]


class CsvSink:
    """Append each finished point to a CSV file as it arrives; knows which points are done."""

    def __init__(self, path: str | Path, keys: Sequence[str], resume: bool):
        self.path = Path(path)
        self.columns = ["index", "combo", *keys, *RESULT_FIELDS]
        self.done: dict[tuple, dict] = {}
        if resume and self.path.exists():
            with open(self.path, newline="", encoding="utf-8") as fh:
                rows = list(csv.DictReader(fh))
            if rows and list(rows[0].keys()) != self.columns:
                raise CaseError(
                    f"{self.path}: columns {list(rows[0])} do not match this sweep "
                    f"({self.columns}); use another --out or drop --resume",
                    key="--resume",
                )
            for r in rows:
                key = (r["combo"], *(repr(float(r[k])) for k in sorted(keys)))
                self.done[key] = r
        elif self.path.exists():
            self.path.unlink()
        self._keys = list(keys)
        if not self.path.exists():
            self.path.parent.mkdir(parents=True, exist_ok=True)
            with open(self.path, "w", newline="", encoding="utf-8") as fh:
                csv.writer(fh).writerow(self.columns)

    def write(self, task: Task, result: Mapping[str, Any]) -> None:
        row = [
            task.index,
            task.label,
            *(repr(task.overrides[k]) for k in self._keys),
            *(repr(result[k]) if result[k] is not None else "" for k in RESULT_FIELDS),
        ]
        with open(self.path, "a", newline="", encoding="utf-8") as fh:
            csv.writer(fh).writerow(row)
            fh.flush()


def sweep(
    case: Any,
    varies: Sequence[Vary],
    psets: Mapping[str, Mapping[str, Any] | None],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    out: str | Path | None = None,
    resume: bool = False,
    options: Mapping[str, Any] | None = None,
    progress: bool = False,
) -> "SweepResult":
    """Run the grid of ``varies`` for every parameter set in ``psets`` (label → set).

    A label ``STEEL/FLUID/ROCK`` runs with the case's ``[fluids.FLUID]`` table when it has one.
    """
    points = grid(varies)
    keys = [v.key for v in varies]
    tasks = []
    for label, pset in psets.items():
        fluid = label.split("/")[1] if label.count("/") == 2 else None
        for p in points:
            tasks.append(Task(len(tasks), label, p, fluid, pset))
    sink = CsvSink(out, keys, resume) if out else None
    todo = [t for t in tasks if sink is None or t.key() not in sink.done]
    t0 = time.perf_counter()
    fresh = execute(
        case,
        todo,
        workers=workers,
        scheduler=scheduler,
        options=options,
        on_result=sink.write if sink else None,
        progress=progress,
    )
    rows = []
    for t in tasks:
        if t.index in fresh:
            r = fresh[t.index]
        else:
            old = sink.done[t.key()]
            r = {k: (float(old[k]) if old[k] != "" else None) for k in RESULT_FIELDS}
        rows.append({"index": t.index, "combo": t.label, **t.overrides, **r})
    return SweepResult(
        case=getattr(case, "name", "case"),
        varies=tuple(varies),
        rows=tuple(rows),
        skipped=len(tasks) - len(todo),
        elapsed_s=time.perf_counter() - t0,
        out=str(out) if out else None,
        index=getattr(case, "wob_index", "net"),
    )


@dataclass(frozen=True)
class SweepResult:
    """All points of a sweep (fresh and resumed), in grid order.

    Each row has ``delta_wob_N`` (the reading ``index`` names) and both readings,
    ``delta_wob_net_N`` and ``delta_wob_static_to_dynamic_N`` (also the CSV's columns);
    :meth:`to_dict` adds them as ``"indices"`` too, as ``aotsim run`` and ``wob`` do.
    """

    case: str
    varies: tuple[Vary, ...]
    rows: tuple[dict, ...]
    skipped: int
    elapsed_s: float
    out: str | None
    index: str = "net"

    def best(self) -> dict[str, dict]:
        """Per combination, the point with the largest ΔWOB."""
        out: dict[str, dict] = {}
        for r in self.rows:
            cur = out.get(r["combo"])
            if r["delta_wob_N"] is not None and (
                cur is None or r["delta_wob_N"] > cur["delta_wob_N"]
            ):
                out[r["combo"]] = r
        return out

    def to_dict(self) -> dict[str, Any]:
        return {
            "case": self.case,
            "index": self.index,
            "vary": [v.to_dict() for v in self.varies],
            "rows": [
                dict(r)
                | {
                    "indices": {
                        "net_N": r.get("delta_wob_net_N"),
                        "static_to_dynamic_N": r.get("delta_wob_static_to_dynamic_N"),
                    }
                }
                for r in self.rows
            ],
            "points": len(self.rows),
            "skipped": self.skipped,
            "elapsed_s": self.elapsed_s,
            "out": self.out,
            "best": self.best(),
        }

    def to_pandas(self):
        """One row per point; SI units in the column names (:mod:`aotsim.field.show`)."""
        from aotsim.field.show import sweep_frame

        return sweep_frame(self)

    def plot(self, ax: Any = None, combo: str | None = None) -> Any:
        """The heat map or lines of one combination (default the first), as ``--plots`` draws
        it (:func:`aotsim.field.figures.draw_sweep`); the Axes."""
        from aotsim.field.figures import draw_sweep

        combos = list(dict.fromkeys(r["combo"] for r in self.rows))
        if not combos:
            raise ValueError("the sweep has no points to plot")
        if combo is not None and combo not in combos:
            raise ValueError(f"no points for {combo!r}; the sweep has {combos}")
        if ax is None:
            import matplotlib.pyplot as plt

            ax = plt.figure(figsize=(6.4, 4.6)).add_subplot()
        return draw_sweep(self, combo or combos[0], ax)

    def _repr_html_(self) -> str:
        from aotsim.field.show import sweep_html

        return sweep_html(self)

    def __repr__(self) -> str:
        keys = ", ".join(v.key for v in self.varies)
        return f"SweepResult({self.case}: {len(self.rows)} points over {keys}, index {self.index})"
