"""Where independent runs go: serially, on a thread pool, or on Dask distributed.

A :class:`Task` is one run (a case with overrides, a fluid and a parameter set);
:func:`execute` runs a list of them and hands each result over as it arrives:

* ``workers=0``: one after another in this process;
* ``scheduler="threads"``: ``workers`` threads in this process. The solver's
  kernel releases the GIL (about 2 % of a JHW-X run holds it,
  ``scripts/bench_batch.py``), so threads scale like processes without a
  cluster to start or kernels to load per worker;
* otherwise a Dask ``LocalCluster`` of ``workers`` processes, or the running
  cluster at the address ``scheduler``.

The solver is deterministic, so a run gives the same numbers wherever it runs.
Used by :mod:`aotsim.field.sweep` (grids of overrides) and :mod:`aotsim.field.combos`
(ΔWOB per combination with its uncertainty).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

__all__ = ["RESULT_FIELDS", "Task", "execute", "local_cluster", "run_point", "run_task"]

RESULT_FIELDS = (
    "delta_wob_N",
    "delta_wob_net_N",
    "delta_wob_static_to_dynamic_N",
    "vibration_length_m",
    "hookload_pre_N",
    "hookload_avg_N",
    "friction_pre_N",
    "friction_avg_N",
    "wob_N",
    "wall_speed_m_s",
    "elapsed_s",
)


def run_point(
    case: Any,
    overrides: Mapping[str, float],
    pset: Mapping[str, Any] | None,
    fluid: str | None = None,
    options: Mapping[str, Any] | None = None,
) -> dict:
    """Run one point: the case with ``overrides`` (and ``[fluids.FLUID]``), one parameter set."""
    from aotsim.solver import run

    c = case.for_fluid(fluid) if fluid else case
    if overrides:
        c = c.replace(dict(overrides))
    res = run(c, pset, **dict(options or {}))
    d = res.to_dict()
    d["delta_wob_net_N"] = d["indices"]["net_N"]
    d["delta_wob_static_to_dynamic_N"] = d["indices"]["static_to_dynamic_N"]
    return {k: _float(d.get(k)) for k in RESULT_FIELDS}


def _float(x: Any) -> float | None:
    return None if x is None else float(x)


def run_task(case: Any, t: Task, options: Mapping[str, Any] | None = None) -> dict:
    """:func:`run_point` for a task; a tolerant task turns a failure into a result."""
    if not t.tolerant:
        return run_point(case, t.overrides, t.pset, t.fluid, options)
    try:
        return run_point(case, t.overrides, t.pset, t.fluid, options)
    except ValueError as exc:  # CaseError, UnstableStepError, SimulationError
        return {k: None for k in RESULT_FIELDS} | {"error": " ".join(str(exc).split())}


@dataclass(frozen=True)
class Task:
    """A unit of work: a point of the grid for one parameter set (or wall friction law).

    ``tolerant``: a point whose case cannot run (a bad override, an unstable
    step, a blow-up) gives ``{"delta_wob_N": None, "error": message}`` instead
    of failing the whole batch (the model-form band's cases).
    """

    index: int
    label: str
    overrides: Mapping[str, Any]
    fluid: str | None = None
    pset: Any = field(default=None, compare=False)
    tolerant: bool = False

    def key(self) -> tuple:
        return (self.label, *(f"{self.overrides[k]!r}" for k in sorted(self.overrides)))


def local_cluster(n_workers: int):
    """A Dask ``LocalCluster`` of ``n_workers`` single-threaded worker processes.

    Dask's statistical profiler is off in its workers: it samples the running
    task's stack every 10 ms, which cost 17 % of the wall time of four diagnoses
    on two workers (34.9 s → 28.9 s, 2026-12-18); nobody reads its profiles here.
    """
    import logging

    import dask
    from dask.distributed import LocalCluster

    with dask.config.set({"distributed.worker.profile.enabled": False}):
        return LocalCluster(
            n_workers=n_workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )


def execute(
    case: Any,
    tasks: Sequence[Task],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    options: Mapping[str, Any] | None = None,
    on_result: Callable[[Task, dict], None] | None = None,
    progress: bool = False,
) -> dict[int, dict]:
    """Run ``tasks``; serially when ``workers == 0``, else on Dask distributed.

    Parameters
    ----------
    workers : number of worker processes of a local cluster, or of threads (default: the
        CPU count).
    scheduler : address of a running Dask scheduler (``tcp://host:8786``), wins over
        ``workers``; or ``"threads"``: ``workers`` threads in this process.
    on_result : called with (task, result) as each result arrives (in completion order).
    """
    results: dict[int, dict] = {}
    bar = _bar(len(tasks), progress)
    if workers == 0 and scheduler is None:
        for t in tasks:
            r = run_task(case, t, options)
            results[t.index] = r
            if on_result:
                on_result(t, r)
            bar.update(1)
        bar.close()
        return results
    if scheduler == "threads":
        import os
        from concurrent.futures import ThreadPoolExecutor, as_completed as done

        with ThreadPoolExecutor(max_workers=workers or os.cpu_count() or 1) as pool:
            tfuts = {pool.submit(run_task, case, t, options): t for t in tasks}
            try:
                _gather(done(tfuts), tfuts, results, on_result, bar)
            finally:
                bar.close()
                for fut in tfuts:
                    fut.cancel()
        return results
    import logging

    from dask.distributed import Client, as_completed

    logging.getLogger("distributed").setLevel(logging.ERROR)
    cluster = None
    if scheduler is None:
        import os

        cluster = local_cluster(workers or os.cpu_count() or 1)
    client = Client(scheduler or cluster)
    try:
        case_f = client.scatter(case, broadcast=True)
        futs = {
            client.submit(
                run_task,
                case_f,
                t,
                dict(options or {}),
                key=f"point-{t.index}-{time.time_ns()}",
                pure=False,
            ): t
            for t in tasks
        }
        _gather(as_completed(futs), futs, results, on_result, bar)
    finally:
        bar.close()
        client.close()
        if cluster is not None:
            cluster.close()
    return results


class _NoBar:
    def update(self, n: int) -> None:
        pass

    def close(self) -> None:
        pass


def _bar(total: int, show: bool):
    if not show:
        return _NoBar()
    from tqdm import tqdm

    return tqdm(total=total, desc="sweep", unit="run")


def _gather(completed, futures, results, on_result, bar) -> None:
    """Results of ``futures`` (future -> task) in the order ``completed`` yields them."""
    for fut in completed:
        t = futures[fut]
        r = fut.result()
        results[t.index] = r
        if on_result:
            on_result(t, r)
        bar.update(1)
