"""Results that show themselves in a notebook (issue 22): an HTML table with the verdict,
a short repr, a frame with units in the column names, and the report's panels on an Axes
whose data are the result's own."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest

from aotfit import synth
from aotfit.diagnose import compare, diagnose, explain
from aotfit.identify import fit

matplotlib.use("Agg")

STRIBECK = {"mu_c": 0.2, "mu_s": 0.3, "v_s": 1e-3, "delta": 1.0}
V5 = (0.1, 0.3, 1.0, 3.0, 6.0)


@pytest.fixture(scope="module")
def logs():
    return [synth.tribometer("stribeck+viscous", {**STRIBECK, "c_v": 150.0},
                             velocities_mm_s=V5, stage_duration=40.0, seed=3)]  # fmt: skip


@pytest.fixture(scope="module")
def diagnosis(logs):
    return diagnose("stribeck", logs, seed=0)


def test_diagnosis_shows_its_candidate_table_and_verdict(diagnosis):
    d = diagnosis
    html = d._repr_html_()
    assert d.verdict in html and "<script" not in html and "<table>" in html
    rows = d.candidates()
    assert html.count("<tr>") == len(rows) + 1  # the header and one row per candidate
    df = d.to_pandas()
    assert list(df.index) == [c["effect"] for c in rows]  # one row per candidate effect
    top = next(c for c in rows if c["counted"])
    assert top["effect"] == "viscous" and df.loc["viscous", "counted"]
    assert df.loc["viscous", "delta_bic [-]"] == top["delta_bic"]
    assert "rmse_after [N]" in df.columns
    assert repr(d).startswith("Diagnosis(stribeck: ") and "viscous" in repr(d)
    assert len(repr(d)) < 200


def test_diagnosis_plot_draws_the_measured_and_model_curves(diagnosis):
    d = diagnosis
    ax = d.plot()
    labels = [ln.get_label() for ln in ax.lines]
    assert labels[0] == "measured" and labels[1] == "stribeck" and "stribeck+viscous" in labels
    data = d.data
    shown = ax.lines[1].get_ydata()
    model = d.base.residuals + data.y
    step = max(1, int(np.ceil(data.n / 6000)))
    assert np.allclose(shown, model[::step])  # the plotted model is the fit's prediction
    assert np.allclose(ax.lines[0].get_ydata(), data.y[::step])
    res = d.plot(kind="residuals")
    assert np.allclose(res.lines[0].get_ydata(), -d.base.residuals[::step])
    assert d.plot(kind="stribeck").get_xscale() == "log"
    with pytest.raises(ValueError, match="kind must be one of"):
        d.plot(kind="nope")
    with pytest.raises(ValueError, match="error fall of an explanation"):
        d.plot(kind="steps")


def test_fit_comparison_and_explanation_show_themselves(logs):
    res = fit("stribeck", logs, seed=0)
    df = res.to_pandas()
    assert list(df.index) == list(res.params)
    assert df.loc["mu_c", "value"] == res.params["mu_c"].value
    assert df.loc["mu_c", "rel_stderr [-]"] == pytest.approx(
        res.params["mu_c"].stderr / res.params["mu_c"].value
    )
    html = res._repr_html_()
    assert "mu_c" in html and "rmse" in html and repr(res).startswith("FitResult(stribeck:")
    c = compare(["coulomb", "stribeck"], logs, seed=0)
    assert "best" in c._repr_html_() and list(c.to_pandas().index) == ["coulomb", "stribeck"]
    assert c.to_pandas().loc[c.best, "delta_bic [-]"] == 0.0
    ex = explain("stribeck", logs, seed=0, max_steps=2)
    ax = ex.plot()  # the error fall
    assert list(ax.lines[0].get_ydata()) == [s.rmse for s in ex.steps]
    assert list(ex.to_pandas()["model"]) == [s.model for s in ex.steps]
    assert ex.verdict in ex._repr_html_() and "→" in repr(ex)


@pytest.mark.slow
def test_the_shared_reciprocating_file_in_a_notebook():
    """The acceptance of issue 22 on the real file: table with findings and verdict,
    measured and model curves, one frame row per candidate effect."""
    from aotfit import read_log
    from tests.realfiles import RECIPROCATING

    d = diagnose("coulomb", [read_log(RECIPROCATING)], seed=0)
    html = d._repr_html_()
    assert "dahl" in html and d.verdict in html
    labels = [ln.get_label() for ln in d.plot().lines]
    assert labels[:2] == ["measured", "coulomb"] and len(labels) >= 3
    assert len(d.to_pandas()) == len(d.candidates()) >= 8
