"""The sign rule: positive-work share, auto / as-is / flip, what the log records about it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from aotfit import synth
from aotfit.errors import LogFormatError
from aotfit.logs import Log, ReadOptions, format_log, parse_log_text, positive_work_share, read_log
from aotfit.logs.sign import AMBIGUOUS_FROM, FLIP_ABOVE, decide, sliding

STRIBECK = {"mu_c": 0.3, "mu_s": 0.4, "v_s": 8e-4, "delta": 1.0}


def _shaker(sign: float = 1.0, **kw) -> Log:
    log = synth.shaker("stribeck", STRIBECK, duration=1.0, seed=2)
    columns = {**log.columns, "friction_force": sign * log.friction}
    return Log.from_arrays("shaker", columns, meta=dict(log.meta), **kw)


def test_correctly_signed_log_is_kept() -> None:
    log = _shaker()
    sign = log.provenance["sign"]
    assert sign == {
        "mode": "auto",
        "flipped": False,
        "positive_work_share": 0.0,
        "ambiguous": False,
        "column": "friction_force",
    }
    assert log.warnings == ()


def test_reversed_log_is_flipped_and_says_so() -> None:
    plain, reversed_ = _shaker(), _shaker(-1.0)
    assert reversed_.provenance["sign"]["flipped"] is True
    assert reversed_.provenance["sign"]["positive_work_share"] == 1.0
    assert np.array_equal(reversed_.friction, plain.friction)
    (warning,) = reversed_.warnings
    assert warning == (
        "friction sign flipped: the friction did positive work on the specimen in 100 % of "
        "the sliding power (--force-sign as-is keeps it)"
    )


def test_as_is_keeps_and_warns_flip_flips() -> None:
    kept = _shaker(-1.0, options=ReadOptions(force_sign="as-is"))
    assert kept.provenance["sign"]["flipped"] is False
    assert np.all(kept.friction == -_shaker().friction)
    assert "kept as recorded" in kept.warnings[0]
    flipped = _shaker(options=ReadOptions(force_sign="flip"))
    assert flipped.provenance["sign"]["mode"] == "flip" and flipped.provenance["sign"]["flipped"]
    assert np.all(flipped.friction == -_shaker().friction)


def test_decide_thresholds() -> None:
    assert decide("auto", FLIP_ABOVE + 1e-9) == (True, False)
    assert decide("auto", FLIP_ABOVE) == (False, True)
    assert decide("auto", AMBIGUOUS_FROM) == (False, True)
    assert decide("auto", AMBIGUOUS_FROM - 1e-9) == (False, False)
    assert decide("auto", None) == (False, False)
    assert decide("as-is", 0.99) == (False, False)
    assert decide("flip", 0.0) == (True, False)


def test_ambiguous_share_is_kept_and_flagged() -> None:
    t = np.linspace(0.0, 2.0, 2001)
    v = np.cos(2 * np.pi * t)
    f = np.sign(v) * np.where(t < 1.1, 1.0, -1.0)  # 45 % of the power the wrong way
    log = Log.from_arrays(
        "tribometer", {"time": t, "velocity": v, "friction_force": f}, meta={"normal_load": 1.0}
    )
    sign = log.provenance["sign"]
    assert AMBIGUOUS_FROM <= sign["positive_work_share"] <= FLIP_ABOVE
    assert sign["ambiguous"] and not sign["flipped"]
    assert log.warnings[0].startswith("friction sign ambiguous")


def test_unsigned_force_cannot_be_flipped() -> None:
    with pytest.raises(LogFormatError, match="cannot be combined"):
        ReadOptions(unsigned_force=True, force_sign="flip")


def test_bad_force_sign() -> None:
    with pytest.raises(LogFormatError, match="expected one of auto, as-is, flip"):
        ReadOptions(force_sign="reverse")


def test_sliding_threshold_ignores_noise_at_rest(rng: np.random.Generator) -> None:
    v = np.concatenate([rng.normal(0, 1e-6, 500), np.full(500, 1e-3)])
    mask = sliding(v)
    assert not mask[:500].any() and mask[500:].all()


def test_nothing_slides_gives_no_share() -> None:
    assert positive_work_share(np.zeros(10), np.ones(10)) is None


_finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)


@settings(max_examples=200, deadline=None)
@given(
    v=arrays(np.float64, st.integers(5, 60), elements=_finite),
    data=st.data(),
)
def test_a_log_and_its_negation_have_complementary_shares(v: np.ndarray, data) -> None:
    f = data.draw(arrays(np.float64, v.shape, elements=_finite))
    share = positive_work_share(v, f)
    negated = positive_work_share(v, -f)
    assume(share is not None)
    assert negated is not None
    assert share + negated == pytest.approx(1.0, abs=1e-9)
    assert 0.0 <= share <= 1.0


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), amplitude=st.floats(1e-4, 5e-3))
def test_flipping_twice_is_identity(seed: int, amplitude: float) -> None:
    log = synth.shaker("coulomb", {"mu_c": 0.3}, duration=0.5, amplitude=amplitude, seed=seed)
    once = parse_log_text(format_log(log), options=ReadOptions(force_sign="flip"))
    twice = parse_log_text(format_log(once), options=ReadOptions(force_sign="flip"))
    assert np.allclose(twice.friction, log.friction, rtol=1e-9, atol=1e-12)
    assert once.provenance["sign"]["positive_work_share"] == pytest.approx(
        log.provenance["sign"]["positive_work_share"], abs=1e-3
    )


def test_shared_real_file_is_flipped_automatically(real_file: Path) -> None:
    log = read_log(real_file)
    sign = log.provenance["sign"]
    assert sign["mode"] == "auto" and sign["flipped"] is True
    assert sign["positive_work_share"] == pytest.approx(0.824, abs=0.005)
    assert log.warnings[0].startswith(
        "friction sign flipped: the friction did positive work on the specimen in 82 %"
    )
    as_is = read_log(real_file, ReadOptions(force_sign="as-is"))
    assert as_is.provenance["sign"]["flipped"] is False
    assert np.array_equal(as_is.friction, -log.friction)


def test_bundled_logs_are_kept() -> None:
    root = Path(__file__).resolve().parents[3] / "datasets" / "logs"
    paths = sorted(root.rglob("*_r1.csv"))[:6]
    assert len(paths) == 6, f"expected 6 bundled first replicates under {root}, found {len(paths)}"
    for path in paths:
        sign = read_log(path).provenance["sign"]
        assert not sign["flipped"] and sign["positive_work_share"] < 0.1, path
