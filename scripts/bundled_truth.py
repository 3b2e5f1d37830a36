"""The bundled logs' truth as parameter sets, one per steel–fluid–rock combination.

``datasets/logs/truth.json`` holds the parameters each bundled tribometer log was
generated with (stribeck+viscous, lab load 40 N). :func:`bundled_sets` averages
them over the replicates of a combination into the parameter-set form
``aotsim run`` takes. Used by ``scripts/review_figures.py`` and
``tests/aotsim/test_validation.py``.
"""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TRUTH = ROOT / "datasets" / "logs" / "truth.json"


def bundled_sets(path: Path = TRUTH) -> dict[str, dict]:
    """combo -> stribeck+viscous set: the mean of the bundled replicates' truth."""
    acc: dict[str, list] = defaultdict(list)
    for e in json.loads(Path(path).read_text()):
        if e["kind"] == "tribometer":
            acc[f"{e['steel']}/{e['fluid']}/{e['rock']}"].append(e["truth"])
    return {
        combo: {
            "model": "stribeck+viscous",
            "params": {k: float(np.mean([d[k] for d in rows])) for k in rows[0]},
            # the tribometer protocol's stages reach 6 mm/s: the fitted speed range
            "constants": {"n_ref": 40.0, "v_max": 6e-3},
            "combo": combo,
        }
        for combo, rows in acc.items()
    }
