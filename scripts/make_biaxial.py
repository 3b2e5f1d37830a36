#!/usr/bin/env python
"""Write a synthetic noisy biaxial (double-direct shear) velocity-step log as CSV.

Load-point velocity 2.3 -> 23 -> 229 µm/s at 75 MPa, then again at 100 MPa (mu 0.51 and
0.49 at the first velocity), ±25 µm uniform noise on every displacement sample over the
middle 60 % of the test, friction and normal forces in N over 25 cm², no stiffness and
no velocity column (see aotfit.synth_rsf.biaxial_log).

Usage: ``python scripts/make_biaxial.py OUT.csv [--seed 1] [--dt 0.005]``
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from aotfit.logs import format_log
from aotfit.synth_rsf import biaxial_log


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--dt", type=float, default=5e-3, help="sample step [s]")
    args = ap.parse_args()
    test = biaxial_log(seed=args.seed, dt=args.dt)
    lg = test.log  # as the rig records it: no velocity column (the reader derives it)
    columns = {k: np.asarray(v) for k, v in lg.columns.items() if k != "velocity"}
    text = format_log(kind=lg.kind, columns=columns, meta={}, units={"displacement": "um"})
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text, encoding="utf-8")
    truth = {**test.truth.to_dict(), "beta": test.extra["beta"], "noise_x_m": test.noise_x}
    print(json.dumps({"out": str(args.out), "rows": test.log.n_rows, "truth": truth}))


if __name__ == "__main__":
    main()
