"""Measure the positive-work share that ``--force-sign auto`` decides on, for every kind of log.

Prints one line per log: the share of the sliding power in which the recorded
friction force points against the velocity (see ``aotfit/logs/sign.py``), and
what ``auto`` does with it. Logs:

- the bundled tribometer and shaker logs (``datasets/logs``);
- synthetic logs of :mod:`aotfit.synth`: Stribeck tribometer, Dahl shaker logs with
  a pre-sliding distance (mu_c N / sigma0) of 10 % to 300 % of the vibration
  amplitude, from rest and sliding, and a LuGre shaker log;
- the real file ``datasets/real/frictionmodels_test_data_2.txt`` (bundled as
  published).

Run from the repository root: ``.venv/bin/python scripts/measure_sign_shares.py``.
The output is quoted in ``docs/log-format.md`` (*Sign rule*).
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REAL = ROOT / "datasets" / "real" / "frictionmodels_test_data_2.txt"


def _line(label: str, log) -> str:
    sign = log.provenance["sign"]
    share = sign["positive_work_share"]
    shown = "  none" if share is None else f"{share:6.3f}"
    verdict = "flip" if sign["flipped"] else ("ambiguous" if sign["ambiguous"] else "as-is")
    return f"{shown}  {verdict:9s}  {label}"


def _synthetic():
    from aotfit import synth

    yield (
        "synth tribometer stribeck+viscous",
        synth.tribometer(
            "stribeck+viscous",
            {"mu_c": 0.3, "mu_s": 0.4, "v_s": 8e-4, "delta": 1.0, "c_v": 40.0},
            stage_duration=30.0,
        ),
    )
    amplitude, force = 2e-4, 0.25 * 40.0
    for ratio in (0.1, 0.3, 1.0, 3.0):
        sigma0 = force / (ratio * amplitude)
        for start in ("sliding", "rest"):
            yield (
                f"synth shaker dahl, pre-sliding {100 * ratio:.0f} % of the amplitude, "
                f"start {start}",
                synth.shaker(
                    "dahl",
                    {"mu_c": 0.25, "sigma0": sigma0, "alpha": 1.0},
                    amplitude=amplitude,
                    start=start,
                ),
            )
    yield (
        "synth shaker lugre",
        synth.shaker("lugre", {"mu_c": 0.25, "sigma0": 2e5, "sigma1": 0.0}, amplitude=amplitude),
    )


def main() -> int:
    from aotfit.logs import read_log

    print("share   auto       log")
    for path in sorted((ROOT / "datasets" / "logs").rglob("*.csv")):
        print(_line(str(path.relative_to(ROOT)), read_log(path)))
    for label, log in _synthetic():
        print(_line(label, log))
    print(_line(str(REAL.relative_to(ROOT)), read_log(REAL)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
