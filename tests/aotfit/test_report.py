"""Tests of aotfit.report: text tables, the self-contained HTML report in a real headless
browser (Debian chromium), and the PNG-only mode."""

from __future__ import annotations

import re
import os
import shutil
import subprocess

import numpy as np
import pytest

from aotfit import synth
from aotfit.data import prepare
from aotfit.diagnose import compare, diagnose, explain
from aotfit.identify import fit
from aotfit.logs import ReadOptions, read_log
from aotfit.report import (
    format_comparison,
    format_diagnosis,
    format_step,
    render_html,
    write_pngs,
    write_report,
)
from aotfit.report.figures import figures
from tests.realfiles import RECIPROCATING

PROFILES = RECIPROCATING.parents[1] / "profiles"

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")

TRUTH = dict(mu_c=0.25, mu_s=0.35, v_s=5e-4, delta=1.0, c_v=150.0)
V = (0.1, 0.3, 1.0, 3.0, 6.0)
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def tri_logs():
    return [
        synth.tribometer("stribeck+viscous", TRUTH, velocities_mm_s=V, stage_duration=30, seed=2)
    ]


@pytest.fixture(scope="module")
def diag(tri_logs):
    return diagnose("stribeck", tri_logs, apply=True)


@pytest.fixture(scope="module")
def shaker_diag():
    log = synth.shaker("dahl", dict(mu_c=0.3, sigma0=2e5, alpha=1.0), duration=1.0, seed=2)
    return diagnose("coulomb", [log])


def test_text_formats(diag, tri_logs):
    text = format_diagnosis(diag, next_command="aotfit fit a.csv --model stribeck+viscous")
    assert "where it fails:" in text and "% of the squared error is in" in text
    assert "verdict: missing: viscous" in text
    assert "applied stribeck+viscous" in text and "c_v" in text
    cmp_ = compare(["coulomb", "stribeck"], tri_logs)
    table = format_comparison(cmp_)
    assert "ΔBIC" in table and "best (lowest BIC): stribeck" in table
    ex = explain("stribeck", tri_logs, max_steps=1)
    assert "added viscous" in format_step(ex.steps[-1])


def test_html_is_self_contained(diag, tmp_path):
    path = write_report(diag, tmp_path / "r.html")
    text = path.read_text(encoding="utf-8")
    assert "<script" not in text
    assert not re.search(r"""(src|href)=['"]?(https?:|//)""", text)
    imgs = re.findall(r"src='data:image/png;base64,", text)
    assert len(imgs) >= 3  # time, stribeck curve, residuals
    assert "Where it fails" in text and "stribeck+viscous" in text


def _figure(obj, stem):
    return next(fig for name, _, fig in figures(obj) if name == stem)


def test_shaker_report_has_hysteresis_loops(shaker_diag):
    """The loop panel draws the last two cycles: measured force against displacement, and
    the model's force on the same samples."""
    assert "fig-hysteresis" in render_html(shaker_diag)
    ax = _figure(shaker_diag, "hysteresis").axes[0]
    lines = {ln.get_label(): ln for ln in ax.lines}
    log, data, base = shaker_diag.data.logs[0], shaker_diag.data, shaker_diag.base
    f_hz = float(log.meta["frequency"])
    last = log.t >= log.t.max() - 2.0 / f_hz
    assert 0.15 * log.n_rows < last.sum() < 0.25 * log.n_rows  # two cycles of 1 s at 10 Hz
    measured = lines["measured"]
    np.testing.assert_allclose(measured.get_xdata(), log.x[last] * 1e6)
    np.testing.assert_allclose(measured.get_ydata(), log.friction[last])
    model = lines[shaker_diag.model]
    np.testing.assert_allclose(model.get_ydata(), (base.residuals + data.y)[last])
    # the loop is a loop: the measured force at one displacement differs by direction
    up = log.v[last] > 0
    assert np.ptp(log.friction[last]) > 1.5 * 0.3 * 40
    assert np.median(log.friction[last][up]) > 0 > np.median(log.friction[last][~up])


def test_png_only_mode(shaker_diag, tmp_path):
    paths = write_pngs(shaker_diag, tmp_path / "png")
    assert {p.name for p in paths} >= {"time.png", "hysteresis.png", "residuals.png"}
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


_CHECK = """<script>
var errors = [];
window.addEventListener('error', function (e) {
  errors.push((e.target && e.target.id) || e.message || 'error'); }, true);
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images);
  var bad = imgs.filter(function (i) { return !(i.complete && i.naturalWidth > 0); });
  var d = document.createElement('div');
  d.id = 'imgcheck';
  d.textContent = 'images=' + imgs.length + ' bad=' + bad.length + ' errors=' + errors.length;
  document.body.appendChild(d);
});
</script>"""


# CI installs chromium (.ci/run), so there the check must run: a missing browser fails it
@pytest.mark.skipif(
    CHROMIUM is None and not os.environ.get("CI"),
    reason="chromium is not installed here (.ci/run installs it; in CI this test cannot skip)",
)
def test_report_loads_in_headless_chromium(diag, shaker_diag, tmp_path):
    for name, obj in (("tri", diag), ("shaker", shaker_diag)):
        html = render_html(obj)
        n_img = html.count("<img ")
        # the check script goes in a copy: the report itself carries no scripts
        page = tmp_path / f"{name}.html"
        page.write_text(html.replace("<head>", "<head>" + _CHECK, 1), encoding="utf-8")
        profile = tmp_path / f"profile-{name}"
        cmd = [
            CHROMIUM,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            f"--user-data-dir={profile}",
            "--virtual-time-budget=10000",
            "--dump-dom",
            page.as_uri(),
        ]
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        assert out.returncode == 0, out.stderr[-2000:]
        m = re.search(r"images=(\d+) bad=(\d+) errors=(\d+)", out.stdout)
        assert m, out.stdout[-2000:] + out.stderr[-2000:]
        assert int(m.group(1)) == n_img >= 3
        assert m.group(2) == "0" and m.group(3) == "0"
        shot = tmp_path / f"{name}.png"
        subprocess.run(
            cmd[:-2] + [f"--screenshot={shot}", "--window-size=1000,1400", page.as_uri()],
            capture_output=True,
            timeout=120,
        )
        assert shot.exists() and shot.stat().st_size > 10_000


def test_stribeck_curve_of_a_fit_with_a_replicate_term(tmp_path):
    """A joint fit with one level per log (``replicate``) is drawn at the mean log.

    The diagnosis of replicates with level scatter suggests e.g.
    stribeck+replicate+viscous; the Stribeck-curve figure evaluated it without the
    logs' level parameters and the report failed with "unknown parameters rep_1".
    """
    logs = [
        synth.tribometer(
            "stribeck+viscous", dict(TRUTH, mu_c=mc), velocities_mm_s=V, stage_duration=10, seed=s
        )
        for s, mc in enumerate((0.24, 0.25, 0.26))
    ]
    cmp_ = compare(["stribeck", "stribeck+replicate"], logs)
    res = cmp_.models[1].fit
    assert res.values["rep_1"] != 0.0
    text = write_report(cmp_, tmp_path / "r.html").read_text(encoding="utf-8")
    assert "Stribeck curve" in text
    ax = _figure(cmp_, "stribeck").axes[0]
    curve = next(ln for ln in ax.lines if ln.get_label() == "stribeck+replicate (mean replicate)")
    v = curve.get_xdata() * 1e-3  # mm/s -> m/s
    p = res.values
    mean_level = p["mu_c"] + (p["mu_s"] - p["mu_c"]) * np.exp(-((v / p["v_s"]) ** p["delta"]))
    np.testing.assert_allclose(curve.get_ydata(), mean_level, rtol=1e-9)
    # the measured steady levels: the three logs' stribeck+viscous truth at their stage speeds
    measured = ax.containers[0]  # the forward errorbar
    speed, level = (np.asarray(a, dtype=float) for a in measured.lines[0].get_data())
    assert len(speed) == 3 * len(V)
    for mc, s0 in zip((0.24, 0.25, 0.26), range(0, 3 * len(V), len(V))):
        vv = speed[s0 : s0 + len(V)] * 1e-3
        truth = mc + (0.35 - mc) * np.exp(-vv / 5e-4) + 150.0 * vv / 40.0
        np.testing.assert_allclose(level[s0 : s0 + len(V)], truth, rtol=0.01)


def test_stribeck_panel_of_the_shared_reciprocating_file():
    """The panel's measured level is the force plateau of the sliding strokes.

    The plateau is computed here from the file's own columns (numpy, not the reader):
    the velocity by central differences of the position, the samples at ≥ 95 % of the
    top speed (the strokes' sliding part), the median of |F|/N there. The panel used to
    show 0.18–0.21 against this 0.46–0.47.
    """
    raw = np.loadtxt(RECIPROCATING, skiprows=1)
    t, normal, x, force = raw.T  # s, µN, mm, µN
    v = np.gradient(x, t)
    speed = np.abs(v)
    top = speed >= 0.95 * np.quantile(speed, 0.99)
    plateau = float(np.median(np.abs(force[top]) / normal[top]))
    assert 0.44 < plateau < 0.49
    log = read_log(RECIPROCATING, ReadOptions(profile=PROFILES / "frictionmodels.toml"))
    data = prepare([log])
    res = fit("coulomb+dahl+offset", data, seed=0)
    from aotfit.report.figures import fig_stribeck

    ax = fig_stribeck(data, [("coulomb+dahl+offset", res)]).axes[0]
    for container in ax.containers:  # forward, backward
        speed_mm_s, level = (np.asarray(a, dtype=float) for a in container.lines[0].get_data())
        assert len(level) == 1
        assert abs(level[0] - plateau) < 0.02 * plateau
        assert 0.23 < speed_mm_s[0] < 0.26
    # the model's points: the same samples, the same mean
    for direction in ("forward", "backward"):
        pts = next(ln for ln in ax.lines if ln.get_gid() == f"model-0-{direction}")
        assert abs(pts.get_ydata()[0] - plateau) < 0.07 * plateau
