"""Tests of aotfit.report: text tables, the self-contained HTML report in a real headless
browser (Debian chromium), and the PNG-only mode."""

from __future__ import annotations

import re
import os
import shutil
import subprocess

import pytest

from aotfit import synth
from aotfit.diagnose import compare, diagnose, explain
from aotfit.report import (
    format_comparison,
    format_diagnosis,
    format_step,
    render_html,
    write_pngs,
    write_report,
)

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


def test_shaker_report_has_hysteresis_loops(shaker_diag):
    assert "fig-hysteresis" in render_html(shaker_diag)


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
    assert cmp_.models[1].fit.values["rep_1"] != 0.0
    text = write_report(cmp_, tmp_path / "r.html").read_text(encoding="utf-8")
    assert "Stribeck curve" in text
