"""Write ``datasets/profiles/example_umt.csv``: a vendor-style export for the profile example.

What a UMT-type reciprocating tribometer exports: no metadata lines, units in
parentheses, the axes by letter (``Fz`` the normal load, ``Fx`` the friction, as
the load cell on the specimen holder sees it: *against* the motion) and the stage
position in microns. The truth is a Stribeck curve under a 5 N load, made with
:mod:`aotfit.synth` (seeded), so that ``aotfit fit datasets/profiles/example_umt.csv
--profile datasets/profiles/example_umt.toml --model coulomb`` has something to find.

Run from the repository root: ``.venv/bin/python scripts/make_vendor_example.py``.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "datasets" / "profiles" / "example_umt.csv"

TRUTH = {"mu_c": 0.12, "mu_s": 0.18, "v_s": 5e-4, "delta": 1.0}
LOAD_N = 5.0


def main() -> int:
    from aotfit import synth

    log = synth.shaker(
        "stribeck",
        TRUTH,
        frequency=0.2,
        amplitude=2.5e-3,
        duration=100.0,
        rate=40.0,
        normal_load=LOAD_N,
        noise=0.01,
        normal_noise=0.005,
        seed=8,
    )
    lines = ["Time (s),Fx (N),Fz (N),Displ(microns)"]
    for t, f, n, x in zip(log.t, log.friction, log.columns["normal_force"], log.x, strict=True):
        lines.append(f"{t:.3f},{-f:.4f},{n:.4f},{x * 1e6:.2f}")
    OUT.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(
        f"wrote {OUT.relative_to(ROOT)} ({OUT.stat().st_size / 1024:.0f} kB, {len(lines) - 1} rows)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
