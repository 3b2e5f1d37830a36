#!/usr/bin/env python
"""Benchmark of the log reader: a 47 000-row tribometer log (the size of a 13-stage test).

Moved here from tests/aotfit/test_logs.py, where a 0.5 s pass criterion failed on a loaded
machine for reasons unrelated to the code (the test keeps a 10 s liveness bound). Prints
one JSON object: the best and median of ``--repeats`` reads, with the unit registry warm.

Usage: ``python scripts/bench_read.py [--repeats 5]``
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from aotfit.logs import Log, format_log, read_log


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    n = 47_000
    t = np.arange(n) * 1e-3
    v = 1e-3 * np.cos(2 * np.pi * t)
    rng = np.random.default_rng(0)
    log = Log.from_arrays(
        "tribometer",
        {
            "time": t,
            "position": 1e-3 / (2 * np.pi) * np.sin(2 * np.pi * t),
            "velocity": v,
            "normal_force": 40 + rng.normal(0, 0.1, n),
            "friction_force": 12 * np.sign(v),
            "stage": np.repeat(np.arange(47.0), 1000),
        },
    )
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "big.csv"
        path.write_text(format_log(log), encoding="utf-8")
        read_log(path)  # the unit registry is built once, lazily
        times = []
        for _ in range(args.repeats):
            start = time.perf_counter()
            read_log(path)
            times.append(time.perf_counter() - start)
    print(json.dumps({"rows": n, "best_s": min(times), "median_s": float(np.median(times))}))


if __name__ == "__main__":
    main()
