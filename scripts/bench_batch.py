"""Throughput of many independent scenarios (issue 10): separate runs against Dask workers.

    .venv/bin/python scripts/bench_batch.py [--combos 2] [--samples 3] [--workers 2]

Runs the same ``aotsim wob``-style table twice on JHW-X: the first
``--combos`` bundled stribeck fits, each with ``--samples`` parameter sets drawn
from a covariance (a made-up 5 % standard error per parameter, as the demo's
fits carry), without the model-form band:

* serially in this process (``workers=0``: one run after another);
* on a local Dask cluster of ``--workers`` processes (``aotsim.field.sweep.execute``,
  what ``aotsim wob --samples`` and ``aotsim sweep`` use);
* on ``--workers`` threads in this process (``scheduler="threads"``), with the
  share of a run that holds the GIL (time outside the kernel), which bounds it.

Every variant is timed warm: one scenario runs first in this process and on
each Dask worker, untimed, so that none pays for loading the numba kernels
(without it the serial table, run first, carried the loading and read 1.5×
slow per scenario).

Reported: wall time and scenarios per minute of each, the ratio, the load
average before and after (the machine is shared: other jobs take cores from
both), the CPU time of the serial table (``time.process_time``) and of the
workers (read on each worker before and after), so the throughput on free
cores can be projected from CPU time, and the projection to the 12 × 20 table
(12 nominal runs + 240 draws).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from bench_solver import BUNDLED_STRIBECK, CASE  # noqa: E402

from aotsim.case import load_case  # noqa: E402
from aotsim.field.combos import combo_wob  # noqa: E402


def pset(combo: str) -> dict:
    mu_c, mu_s, v_s, delta = BUNDLED_STRIBECK[combo]
    vals = {"mu_c": mu_c, "mu_s": mu_s, "v_s": v_s, "delta": delta}
    names = list(vals)
    se = [0.05 * abs(vals[k]) for k in names]
    return {
        "model": "stribeck",
        "combo": combo,
        "target": "coefficient",
        "params": {k: {"value": v} for k, v in vals.items()},
        "covariance": {
            "names": names,
            "matrix": [[se[i] ** 2 if i == j else 0.0 for j in range(4)] for i in range(4)],
        },
    }


def gil_share(case, pset_: dict, combo: str) -> float:
    """Share of one run's CPU time spent outside the kernel (holding the GIL)."""
    import aotsim.solver.frontend as fe
    from aotsim.field.runner import Task, run_task

    task = Task(0, combo, {}, combo.split("/")[1], pset_)
    kernel, inside = fe._kernel, [0.0]

    def timed(*args):
        t = time.thread_time()
        kernel(*args)
        inside[0] += time.thread_time() - t

    fe._kernel = timed
    try:
        t = time.thread_time()
        run_task(case, task)
        total = time.thread_time() - t
    finally:
        fe._kernel = kernel
    return (total - inside[0]) / total


def _warm_worker(case, sets: dict, combos: list) -> None:
    """One scenario on a Dask worker, so that its kernels are loaded before timing."""
    combo_wob(case, sets, combos, samples=0, workers=0, band=False)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--combos", type=int, default=2)
    ap.add_argument("--samples", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)
    case = load_case(CASE)
    combos = list(BUNDLED_STRIBECK)[: a.combos]
    sets = {c: pset(c) for c in combos}
    n = a.combos * (1 + a.samples)
    out = {}
    # warm-up: one scenario in this process first, so that no variant pays for loading
    # (or compiling) the numba kernels; the Dask workers get theirs below
    warm = {combos[0]: sets[combos[0]]}
    t = time.perf_counter()
    combo_wob(case, warm, combos[:1], samples=0, workers=0, band=False)
    print(f"warm-up (one scenario, kernels loaded): {time.perf_counter() - t:.1f} s", flush=True)

    def in_process(label: str, **kw) -> tuple:
        """The table in this process (wall, CPU, ΔWOB per row), printed as one line."""
        load0 = os.getloadavg()[0]
        t, c = time.perf_counter(), time.process_time()
        table = combo_wob(case, sets, combos, samples=a.samples, band=False, **kw)
        wall, cpu = time.perf_counter() - t, time.process_time() - c
        print(
            f"{label:26s} {n} scenarios in {wall:7.1f} s = {60 * n / wall:5.2f} scenarios/min; "
            f"CPU {cpu:6.1f} s ({cpu / n:.2f} s per scenario); "
            f"load {load0:.1f} -> {os.getloadavg()[0]:.1f}",
            flush=True,
        )
        return wall, cpu, [r.delta_wob_N for r in table.rows]

    # serial: one run after another in this process
    out["serial"] = in_process("separate runs (serial)", workers=0)
    # Dask: a local cluster of worker processes, its workers' CPU time read before and after
    from dask.distributed import Client

    from aotsim.field.runner import local_cluster

    t = time.perf_counter()
    cluster = local_cluster(a.workers)  # what aotsim's runner starts
    client = Client(cluster)
    start = time.perf_counter() - t
    # each worker runs the warm-up scenario before the clock starts (not counted)
    client.run(_warm_worker, case, warm, combos[:1])
    cpu0 = sum(client.run(time.process_time).values())
    load0 = os.getloadavg()[0]
    t = time.perf_counter()
    table = combo_wob(
        case, sets, combos, samples=a.samples, scheduler=cluster.scheduler_address, band=False
    )
    wall = time.perf_counter() - t
    cpu = sum(client.run(time.process_time).values()) - cpu0
    client.close()
    cluster.close()
    out["dask"] = (wall + start, cpu, [r.delta_wob_N for r in table.rows])
    print(
        f"{f'Dask, {a.workers} workers':26s} {n} scenarios in {wall + start:7.1f} s "
        f"(cluster start {start:.1f} s) = {60 * n / (wall + start):5.2f} scenarios/min; "
        f"workers' CPU {cpu:6.1f} s ({cpu / n:.2f} s per scenario); "
        f"load {load0:.1f} -> {os.getloadavg()[0]:.1f}",
        flush=True,
    )
    # threads: a pool in this process (scheduler="threads"); the kernel releases the GIL
    out["threads"] = in_process(f"threads, {a.workers}", workers=a.workers, scheduler="threads")
    gil = gil_share(case, sets[combos[0]], combos[0])
    (w2, c2, d2) = out["threads"]
    proj_t = min(a.workers * (out["serial"][1] / c2), 1.0 / max(gil, 1e-9))
    print(
        f"threads: measured {out['serial'][0] / w2:.2f}x under this load; {100 * gil:.1f} % of a "
        f"run holds the GIL -> on {a.workers} free cores at most {proj_t:.2f}x; results "
        f"identical: {all(abs(x - y) <= 1e-9 * abs(x) for x, y in zip(out['serial'][2], d2))}"
    )
    (w0, c0, d0), (w1, c1, d1) = out["serial"], out["dask"]
    same = all(abs(x - y) <= 1e-9 * abs(x) for x, y in zip(d0, d1))
    # on free cores each worker turns its CPU time into wall time: the CPU-bound projection
    proj = a.workers * (c0 / n) / (c1 / n)
    rate_free = 60 * n / (c1 / a.workers + start)
    print(
        f"measured throughput ratio {w0 / w1:.2f}x (target >= 1.7x) under this load; "
        f"CPU per scenario serial {c0 / n:.2f} s, in a worker {c1 / n:.2f} s -> on "
        f"{a.workers} free cores {proj:.2f}x; results identical: {same}"
    )
    print(
        f"12 x 20 table (252 runs): {252 / (60 * n / w0):.0f} min serially at the measured "
        f"rate; on {a.workers} free cores {252 / rate_free:.0f} min "
        f"({rate_free:.1f} scenarios/min)"
    )


if __name__ == "__main__":
    main()
