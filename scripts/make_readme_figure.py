#!/usr/bin/env python
"""Make ``docs/img/overview.png``, the README's picture, from the bundled data.

Left: friction coefficient against sliding speed for one combination: per-stage steady
means of the three tribometer replicates and the fitted Stribeck curve of every fluid and
rock (G105). Right: ΔWOB on the JHW-X case per combination, from ``demo-out/wob.json``
when it exists (run ``make demo`` first), else that panel is left out.

Usage: ``python scripts/make_readme_figure.py [--wob demo-out/wob.json]``
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--wob", default=str(ROOT / "demo-out" / "wob.json"))
    args = ap.parse_args()
    from aotfit.data import prepare
    from aotfit.identify import fit
    from aotfit.logs import read_log
    from aotfit.models import Series, parse_spec

    wob_path = Path(args.wob)
    ncols = 2 if wob_path.exists() else 1
    fig, axes = plt.subplots(1, ncols, figsize=(11 if ncols == 2 else 6, 4.2), squeeze=False)
    ax = axes[0, 0]
    model = parse_spec("stribeck")
    v = np.geomspace(5e-5, 8e-3, 200)
    for fluid, ls in (("WBM", "-"), ("OBM", "--")):
        for rock, color in (("sandstone", "C0"), ("shale", "C1"), ("limestone", "C2")):
            logs = [
                read_log(p)
                for p in sorted(
                    (ROOT / "datasets" / "logs" / "tribometer").glob(f"G105_{fluid}_{rock}_r*.csv")
                )
            ]
            data = prepare(logs, stages=True)
            res = fit(model, data, seed=0)
            pos = data.series.v > 0
            ax.plot(
                data.series.v[pos] * 1e3,
                (data.y / data.series.normal)[pos],
                "o",
                color=color,
                ms=3,
                alpha=0.6,
            )
            mu = model.evaluate(
                res.values, Series.from_segments([(np.arange(v.size), v, 1.0)], steady=True)
            )
            ax.plot(v * 1e3, mu, ls, color=color, label=f"{fluid} {rock}")
    ax.set_xscale("log")
    ax.set_xlabel("sliding speed [mm/s]")
    ax.set_ylabel("friction coefficient [-]")
    ax.set_title("G105: stage means and fitted Stribeck curves")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3, which="both")
    if ncols == 2:
        doc = json.loads(wob_path.read_text())
        ax = axes[0, 1]
        rows = doc["rows"]
        labels = [f"{r['steel']}\n{r['fluid']}\n{r['rock'][:4]}" for r in rows]
        colors = ["C0" if r["fluid"] == "WBM" else "C3" for r in rows]
        ax.bar(range(len(rows)), [r["delta_wob_N"] / 1e3 for r in rows], color=colors)
        ax.set_xticks(range(len(rows)), labels, fontsize=6)
        ax.set_ylabel("ΔWOB [kN]")
        ax.set_title(
            f"{doc['case']}: ΔWOB, {doc.get('model') or 'latest'} fits (blue WBM, red OBM)"
        )
        ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    out = ROOT / "docs" / "img" / "overview.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
