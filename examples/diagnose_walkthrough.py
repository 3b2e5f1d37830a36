"""Walk-through of ``aotfit diagnose``: watch the error fall from Coulomb to Stribeck + viscous.

Makes a tribometer log whose truth is a Stribeck curve plus viscous friction
(0.5 % noise), then

1. fits Coulomb and diagnoses it: it fails at low speed and around reversals,
   the top finding is ``stribeck``;
2. adds Stribeck: the residual now rises with speed, the top finding is ``viscous``;
3. adds viscous: adequate;

and writes the HTML reports and PNG figures used in ``docs/diagnostics.md``.
Finally it loads the user term of ``examples/sqrt_viscous_term.py`` and shows
that ``diagnose`` considers it.

Run: ``python examples/diagnose_walkthrough.py [OUT_DIR]`` (default ``walkthrough-out``).
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

from aotfit import synth
from aotfit.diagnose import diagnose, explain
from aotfit.logs import read_log
from aotfit.models import load_user_terms
from aotfit.report import format_diagnosis, format_step, write_pngs, write_report

HERE = Path(__file__).resolve().parent
TRUTH = dict(mu_c=0.25, mu_s=0.35, v_s=5e-4, delta=1.0, c_v=150.0)
STAGES_MM_S = (0.1, 0.2, 0.4, 0.8, 1.5, 3.0, 6.0)


def main(out: Path) -> dict[str, str]:
    warnings.simplefilter("ignore", RuntimeWarning)
    out.mkdir(parents=True, exist_ok=True)
    log = synth.tribometer(
        "stribeck+viscous",
        TRUTH,
        velocities_mm_s=STAGES_MM_S,
        stage_duration=50,
        seed=7,
        meta={"steel": "S135", "fluid": "WBM", "rock": "sandstone"},
    )
    path = synth.write(log, out / "tribometer.csv")
    logs = [read_log(path)]  # exactly what `aotfit diagnose tribometer.csv` reads

    verdicts = {}
    for step, spec in enumerate(("coulomb", "stribeck", "stribeck+viscous"), start=1):
        d = diagnose(spec, logs)
        print(f"===== step {step}: aotfit diagnose {path.name} --model {spec}")
        print(format_diagnosis(d))
        write_report(d, out / f"step{step}_{spec.replace('+', '_')}.html")
        write_pngs(d, out / f"step{step}")
        verdicts[spec] = d.verdict

    print(f"===== aotfit explain {path.name} --model coulomb")
    ex = explain("coulomb", logs, on_step=lambda s: print(format_step(s)))
    write_report(ex, out / "explain.html")
    write_pngs(ex, out / "explain")
    verdicts["explain"] = ex.final_model

    print("===== a user term: aotfit diagnose ... --terms examples/sqrt_viscous_term.py")
    load_user_terms(HERE / "sqrt_viscous_term.py")
    d = diagnose("stribeck", logs)
    for f in d.tested:
        if f.effect in ("sqrt_viscous", "viscous"):
            print(f"  {f.effect}: ΔBIC {f.delta_bic:.1f}, CV rmse {f.cv_rmse_after:.4g}")
    verdicts["with user term"] = d.verdict
    return verdicts


if __name__ == "__main__":
    result = main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("walkthrough-out"))
    print(result)
