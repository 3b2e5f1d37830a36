"""Words and figures for :mod:`aotfit.diagnose` results: text tables, HTML reports, PNGs.

:func:`write_report` writes one self-contained HTML file (figures embedded as
base64 PNG, no scripts, no external resources, so it opens offline);
:func:`write_pngs` writes the same figures as PNG files only. Figures are drawn
with matplotlib's Agg canvas directly (no pyplot state):

- measured vs model over time, with zooms on a reversal and on one cycle;
- the Stribeck curve: per-stage means ± 2 standard errors and every model's
  steady curve (tribometer data);
- force–displacement hysteresis loops (shaker data), measured and each model;
- residuals against velocity, time since reversal and elapsed time, with the
  most concentrated failing region marked;
- for :func:`aotfit.diagnose.explain`, the rmse and CV rmse of every step.
"""

from aotfit.report.figures import MAX_POINTS, figures, write_pngs
from aotfit.report.html import render_html, write_report
from aotfit.report.text import (
    format_candidates,
    format_comparison,
    format_diagnosis,
    format_step,
)

__all__ = [
    "MAX_POINTS",
    "figures",
    "format_comparison",
    "format_candidates",
    "format_diagnosis",
    "format_step",
    "render_html",
    "write_pngs",
    "write_report",
]
