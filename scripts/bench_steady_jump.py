"""The two-timescale idea of issue 10, measured: jump the creep mode between windows.

    .venv/bin/python scripts/bench_steady_jump.py --params demo-out/parameter_sets.json
        [--combo G105/WBM/shale] [--tau 12] [--gains 0,0.7,0.85] [--time 45]
        [--reference 60008]

The creep after the oscillator starts is a quasi-static mode: the lower string
slides ahead of ROP while it stretches to its new mean tension, and the bit's
creep decays roughly as exp(−t/τ). If it were exactly one mode, the displacement
still to come at the end of a window of length S with mean creep profile c(s)
would be τ·c_end, c_end = c·x/(eˣ − 1), x = S/τ. This script moves the string by
``gain`` × that (displacements U += gain·τ·c_end, velocities v −= gain·c_end)
at the end of every span of two wave round trips while the bit's creep is above
``--min-creep`` × ROP, and prints the window means of ΔWOB against
``--reference`` (a long run's mean, ``scripts/bench_steady.py``). ``gain`` 0 is
the plain run.

The jump is applied from the block callback of the steady rule (the window rule
with an unreachable tolerance, so the run goes to ``--time``); the rule itself
is not changed. τ is given, not estimated: the script measures how the string
responds to a jump, not an estimator of τ. The first span starts one block after
``settle_time``. The bit creep printed for a window that spans a jump includes it.
"""

from __future__ import annotations

import argparse
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from bench_solver import CASE  # noqa: E402

import aotsim.solver.frontend as frontend  # noqa: E402
from aotsim.case import load_case  # noqa: E402
from aotsim.case.friction import from_parameter_set  # noqa: E402
from aotsim.field.psets import read_sets  # noqa: E402


def _jumping(tau: float, gain: float, span_blocks: int, min_creep: float, log: list):
    """A contact_updater replacement that also jumps the creep mode every span."""
    original = frontend.contact_updater

    def make(pb, consts):
        update = original(pb, consts)
        n, rop, bt = pb.chain.n, pb.drive.v_rop, (pb.window[1] - pb.window[0]) * pb.dt
        marks = {"u0": None, "blocks": 0}

        def on_block(s):
            if update is not None:
                update(s)
            if marks["u0"] is None:
                marks["u0"] = s.U[1 : n + 1].copy()  # end of the first block
                return
            marks["blocks"] += 1
            if marks["blocks"] < span_blocks:
                return
            span = marks["blocks"] * bt
            c = (s.U[1 : n + 1] - marks["u0"]) / span - rop
            x = span / tau
            c_end = c * x / math.expm1(x)
            jump = gain > 0 and c[-1] > min_creep * rop
            if jump:
                s.U[1 : n + 1] += gain * tau * c_end
                s.v[:] -= gain * c_end
            log.append(jump)
            marks["u0"], marks["blocks"] = s.U[1 : n + 1].copy(), 0

        return on_block

    return make


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", required=True, help="parameter-set export (latest per combo)")
    ap.add_argument("--combo", default="G105/WBM/shale")
    ap.add_argument("--tau", type=float, default=12.0, help="creep time constant [s]")
    ap.add_argument("--gains", default="0,0.7,0.85")
    ap.add_argument("--min-creep", type=float, default=0.5, help="jump while bit creep > this")
    ap.add_argument("--time", type=float, default=45.0, help="simulated time [s]")
    ap.add_argument("--reference", type=float, required=True, help="steady ΔWOB [N]")
    ap.add_argument("--every", type=float, default=5.0, help="print a window mean every [s]")
    a = ap.parse_args(argv)
    latest = read_sets(None, a.params).latest
    wf = from_parameter_set(latest[a.combo])
    case = load_case(CASE).for_fluid(a.combo.split("/")[1])
    base = frontend.contact_updater
    for gain in (float(g) for g in a.gains.split(",")):
        log: list = []
        pb = frontend.problem_from_case(case, wf, steady_tol=1e-12)
        bt = (pb.window[1] - pb.window[0]) * pb.dt
        ch = pb.chain
        lin = 0.5 * (ch.mass[1:] + ch.mass[:-1]) / ch.ds
        link = np.arange(ch.n - 1) != ch.tool  # the tool spring left out, as the rule does
        kk = ch.k_right[:-1][link]
        transit = float(np.sum(ch.ds * np.sqrt(lin[link] / (kk * ch.ds))))
        span_blocks = max(1, math.ceil(4.0 * transit / bt - 1e-9))
        frontend.contact_updater = _jumping(a.tau, gain, span_blocks, a.min_creep, log)
        try:
            r = frontend.run(
                case, wf, steady_rule="window", steady_tol=1e-12, max_settle_time=a.time
            )
        finally:
            frontend.contact_updater = base
        jumps = sum(log)
        print(f"gain {gain:g}, tau {a.tau:g} s: {jumps} jump(s)")
        next_t = 0.0
        for t_end, dwob, creep in r.settle_history:
            if t_end + 1e-9 >= next_t:
                dev = 100 * (dwob / a.reference - 1)
                print(f"  t {t_end:6.2f} s  ΔWOB {dwob:9.0f} N  {dev:+6.2f} %  creep {creep:+.2f}")
                next_t = t_end + a.every


if __name__ == "__main__":
    main()
