"""Velocity from position: local polynomial regression over a window set by strokes and noise.

The rule (also in ``docs/log-format.md``, *Velocity from position*), with h the median
time step and m = (w − 1)/2 for an odd window of w samples:

1. **Position noise** σ_x from third differences, which cancel the signal up to its
   curvature: σ_x = 1.4826·MAD(Δ³x)/√20 (white noise gives var Δ³x = 20 σ_x²), for the
   whole record and, locally, for each of 200 blocks (at least 50 samples each): a test
   noisy over part of its length is judged by the noise where it is.
2. **Reversals** are counted with hysteresis: x must move back from its running extreme
   by more than max(10 σ_x, 1 % of its range), σ_x the local noise. A log without one
   is a **one-direction** test (a shear test, a velocity step); its velocity is held
   at zero where the noise would reverse it, so the force's sign follows from the
   direction of travel.
3. **Typical speed** V: the median chord speed |x(t+L) − x(t)|/L over a baseline L of
   half the shortest stroke (2 % of the record for a one-direction test).
4. **Window** of a log with reversals: the larger of the stroke rule (5 % of the shortest
   stroke, 5..101 samples) and the noise rule: the smallest window whose velocity noise
   σ_v(w) = σ_x / (h·√(m(m+1)(2m+1)/3)) (the slope of a least-squares quadratic) is at
   most :data:`NOISE_SHARE` of V; never below 5 samples nor above the record. One window
   for the whole log, so the reversals keep their shape.
   A **one-direction** test (velocity steps from slow to 100× faster) gets a window per
   sample: the smallest of the ladder 5, 7, 11, ... (× √2, to a quarter of the record)
   whose σ_v(w), with the local σ_x, is at most NOISE_SHARE of the speed that window
   measures there; where
   none is (a hold), the largest. So a fast stage is differentiated over few samples and
   a slow one over many. No window straddles a **velocity step**: where the median speed
   of consecutive blocks (1/200 of the record) changes by more than 1.5×, the step is
   placed at the breakpoint of the best two-line fit of x nearby and kept where the lines
   either side differ by 1.5× and 5 standard errors (:func:`_prune`); each stretch
   between steps is differentiated on its own (least-squares lines shifted inward at its
   ends), so a step stays a step and the load point's travel is not smeared across it.
   When the noise rule sets a wider window than the stroke rule would, the noise sets
   the velocity resolution and the reader says so in a warning.
   ``--velocity-window`` replaces the rule ("2 s" or a sample count).
5. **Slope**: on a uniform grid (every step within 1 % of the median) a Savitzky-Golay
   first derivative (quadratic, ``mode="interp"``); otherwise the same quadratic fitted
   at the window's actual times (smoothing in sample index would turn timing jitter into
   velocity errors).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aotfit.logs.names import _UNIFORM_TOL, _WINDOW_FRACTION, _WINDOW_MAX, _WINDOW_MIN

#: the noise rule keeps the velocity noise at most this share of the typical speed
NOISE_SHARE = 0.05
#: a reversal counts when x moves back by this many σ_x (and by 1 % of its range)
REVERSAL_SIGMAS = 10.0


@dataclass(frozen=True)
class VelocityEstimate:
    """A velocity derived from position, with how it was derived (SI units).

    Attributes
    ----------
    v : velocity [m/s]
    window : samples in the regression window (odd)
    window_s : that window in time [s] (samples × median step)
    position_noise : σ_x [m]
    resolution : σ_v of the derived velocity, σ_x / (h·√(m(m+1)(2m+1)/3)) [m/s]
    typical_speed : V, the median chord speed [m/s]
    reversals : reversals counted with hysteresis
    one_direction : no reversal: the test slides one way
    rule : what set the window: ``"strokes"``, ``"noise"``, ``"minimum"`` or ``"option"``
    window_range : smallest and largest window used (they differ for a per-sample window)
    velocity_steps : velocity steps found in a one-direction test (no window straddles one)
    """

    v: np.ndarray
    window: int
    window_s: float
    position_noise: float
    resolution: float
    typical_speed: float
    reversals: int
    one_direction: bool
    rule: str
    window_range: tuple[int, int] = (0, 0)
    velocity_steps: int = 0

    @property
    def noise_limited(self) -> bool:
        """The position noise, not the strokes, set the window (and the resolution)."""
        return self.rule == "noise"

    def to_dict(self) -> dict:
        """JSON-ready description (without the array)."""
        return {
            "source": "derived",
            "window_samples": self.window,
            "window_s": self.window_s,
            "position_noise_m": self.position_noise,
            "resolution_m_s": self.resolution,
            "typical_speed_m_s": self.typical_speed,
            "reversals": self.reversals,
            "one_direction": self.one_direction,
            "rule": self.rule,
            "window_range": list(self.window_range),
            "velocity_steps": self.velocity_steps,
        }


def position_noise(x: np.ndarray) -> float:
    """σ_x [unit of x]: 1.4826·MAD(Δ³x)/√20, robust to the signal's curvature and spikes."""
    x = np.asarray(x, dtype=np.float64)
    if x.size < 5:
        return 0.0
    d3 = np.diff(x, 3)
    return 1.4826 * float(np.median(np.abs(d3 - np.median(d3)))) / float(np.sqrt(20.0))


def local_noise(x: np.ndarray, n_blocks: int = 200, min_block: int = 50) -> np.ndarray:
    """σ_x at every sample: :func:`position_noise` of the block (1/200 of the record, at
    least 50 samples) the sample falls in; a log noisy over part of the test only has a
    large σ_x there and a small one elsewhere (a block's σ_x is the largest of its own
    and its two neighbours')."""
    x = np.asarray(x, dtype=np.float64)
    n = x.size
    count = int(max(1, min(n_blocks, n // min_block)))
    edges = np.linspace(0, n, count + 1).astype(np.int64)
    block = np.array([position_noise(x[a:b]) for a, b in zip(edges[:-1], edges[1:])])
    # each block takes the largest of itself and its neighbours: a running extreme set in
    # a noisy stretch is judged by that stretch's noise just after it ends
    padded = np.concatenate([block[:1], block, block[-1:]])
    block = np.maximum(np.maximum(padded[:-2], padded[1:-1]), padded[2:])
    return np.repeat(block, np.diff(edges))


def turning_points(x: np.ndarray, sigma: float | np.ndarray) -> list[int]:
    """Indices of the reversals of `x`: it moves back by max(10 σ, 1 % of its range), σ
    the noise (a number, or one per sample: the larger of the sample's and the running
    extreme's)."""
    span = float(np.ptp(x)) if x.size else 0.0
    if x.size < 3 or span == 0.0 or not np.isfinite(span):
        return []
    thresholds = np.maximum(REVERSAL_SIGMAS * np.broadcast_to(sigma, x.shape), 0.01 * span)
    turns: list[int] = []
    direction = 0
    hi = lo = float(x[0])
    hi_i = lo_i = 0
    h_all = thresholds.tolist()
    for i, (xi, h) in enumerate(zip(x.tolist(), h_all)):
        if xi > hi:
            hi, hi_i = xi, i
        if xi < lo:
            lo, lo_i = xi, i
        # judged by the larger noise of the sample and of the extreme it moves back from
        if direction >= 0 and hi - xi >= max(h, h_all[hi_i]):
            if direction > 0:
                turns.append(hi_i)
            direction, lo, lo_i = -1, xi, i
        elif direction <= 0 and xi - lo >= max(h, h_all[lo_i]):
            if direction < 0:
                turns.append(lo_i)
            direction, hi, hi_i = 1, xi, i
    return turns


def _strokes(n: int, turns: list[int]) -> np.ndarray:  # noqa: D103
    strokes = np.diff([0, *turns, n - 1])
    strokes = strokes[1:-1] if strokes.size >= 3 else strokes
    return strokes[strokes > 0]


def _shortest_stroke(x: np.ndarray) -> int:
    """Samples in the shortest run between reversals (partial end strokes ignored)."""
    x = np.asarray(x, dtype=np.float64)
    strokes = _strokes(x.size, turning_points(x, local_noise(x)))
    return int(strokes.min()) if strokes.size else x.size


def slope_noise(sigma: float, h: float, w: int) -> float:
    """σ_v of a local quadratic's central slope over `w` samples at step `h` [x/s]."""
    m = (w - 1) // 2
    return sigma / (h * np.sqrt(m * (m + 1) * (2 * m + 1) / 3.0)) if m > 0 else np.inf


def _typical_speed(t: np.ndarray, x: np.ndarray, baseline: int) -> float:
    lag = int(min(max(baseline, 1), x.size - 1))
    chord = np.abs(x[lag:] - x[:-lag]) / (t[lag:] - t[:-lag])
    return float(np.median(chord)) if chord.size else 0.0


def _noise_window(sigma: float, h: float, speed: float) -> int:
    """Smallest odd window with slope_noise ≤ NOISE_SHARE·speed (1 when noise-free)."""
    if sigma <= 0.0 or not speed > 0.0:
        return 1
    target = sigma / (h * NOISE_SHARE * speed)  # √(m(m+1)(2m+1)/3) ≥ target
    m = max(1, int(np.floor((1.5 * target**2) ** (1.0 / 3.0))) - 1)
    while np.sqrt(m * (m + 1) * (2 * m + 1) / 3.0) < target:
        m += 1
    return 2 * m + 1


def _window(x: np.ndarray, t: np.ndarray | None = None) -> int:
    """The window of the rule in the module docstring (samples)."""
    t = np.arange(x.size, dtype=np.float64) if t is None else t
    return _choose(t, np.asarray(x, dtype=np.float64), None)[0]


def _choose(t: np.ndarray, x: np.ndarray, window: int | float | None):
    n = x.size
    h = float(np.median(np.diff(t)))
    sigma = position_noise(x)
    turns = turning_points(x, local_noise(x))
    strokes = _strokes(n, turns)
    one_way = not turns
    shortest = int(strokes.min()) if strokes.size else n
    speed = _typical_speed(t, x, n // 50 if one_way else shortest // 2)
    if window is not None:
        w, rule = window, "option"
    else:
        w_stroke = 0 if one_way else min(int(round(_WINDOW_FRACTION * shortest)), _WINDOW_MAX)
        w_noise = _noise_window(sigma, h, speed)
        w, rule = max(w_stroke, w_noise, _WINDOW_MIN), "strokes"
        if w_noise > max(w_stroke, _WINDOW_MIN):
            rule = "noise"
        elif w_stroke < _WINDOW_MIN:
            rule = "minimum"
    w = int(w) | 1
    w = max(3, min(w, n if n % 2 else n - 1))
    return w, rule, h, sigma, speed, len(turns), one_way


def _local_quadratic_slope(t: np.ndarray, x: np.ndarray, w: int) -> np.ndarray:
    """Slope at each sample of a least-squares quadratic through `w` neighbours in time."""
    n = t.size
    slope = np.empty(n)
    for first in range(0, n, 8192):  # chunks bound the (rows, w) temporaries
        centre = np.arange(first, min(first + 8192, n))
        index = np.clip(centre - w // 2, 0, n - w)[:, None] + np.arange(w)
        scale = t[index[:, -1]] - t[index[:, 0]]
        s = (t[index] - t[centre, None]) / scale[:, None]
        y = x[index] - x[centre, None]
        s2 = s * s
        m0, m1, m2 = float(w), s.sum(axis=1), s2.sum(axis=1)
        m3, m4 = (s2 * s).sum(axis=1), (s2 * s2).sum(axis=1)
        r0, r1, r2 = y.sum(axis=1), (y * s).sum(axis=1), (y * s2).sum(axis=1)
        det = m0 * (m2 * m4 - m3 * m3) - m1 * (m1 * m4 - m3 * m2) + m2 * (m1 * m3 - m2 * m2)
        num = m0 * (r1 * m4 - m3 * r2) - r0 * (m1 * m4 - m3 * m2) + m2 * (m1 * r2 - r1 * m2)
        slope[centre] = num / det / scale
    return slope


def _ladder(n: int, widest: int | None = None) -> list[int]:
    out, w = [], float(_WINDOW_MIN)
    top = max(_WINDOW_MIN, n // 4 if widest is None else min(n // 4, widest))
    while int(w) | 1 <= top:
        if not out or (int(w) | 1) > out[-1]:
            out.append(int(w) | 1)
        w *= np.sqrt(2.0)
    return out


def _running_slope(t: np.ndarray, x: np.ndarray, w: int) -> np.ndarray:
    """Least-squares line slope over `w` samples around each sample (the window shifted
    inward at the ends), at the samples' actual times; O(n) by running sums. Centred on a
    uniform grid it equals the quadratic's central slope (the even term is orthogonal)."""
    n = x.size
    w = min(w, n)
    ts = t - t[n // 2]
    xs = x - x[n // 2]
    lo = np.clip(np.arange(n) - (w - 1) // 2, 0, n - w)

    def window_sum(a):
        c = np.concatenate([[0.0], np.cumsum(a)])
        return c[lo + w] - c[lo]

    st, sx = window_sum(ts), window_sum(xs)
    stt, stx = window_sum(ts * ts), window_sum(ts * xs)
    return (w * stx - st * sx) / (w * stt - st * st)


#: a velocity step: the median speed of consecutive blocks changes by this factor
STEP_FACTOR = 1.5


def _adaptive_segment(t, x, sigma, h, widest=None):
    """Per-sample window over one stretch without velocity steps (rule 4).

    Every window is a least-squares line (shifted inward at the stretch's ends): its
    slope's noise σ_x/(h·√(w(w²−1)/12)) does not depend on where in the window the
    sample sits, so the rule holds at the ends too. A window passes when that noise is
    at most NOISE_SHARE of the speed it measures *in the direction of travel*, so an
    estimate thrown backwards by the noise never passes.
    """
    n = x.size
    s = 1.0 if x[-1] >= x[0] else -1.0
    best = np.full(n, np.nan)
    chosen = np.zeros(n, dtype=np.int64)
    for w in _ladder(n, widest):
        v = _running_slope(t, x, w)
        ok = (chosen <= 0) & (slope_noise(sigma, h, w) <= NOISE_SHARE * s * v)
        best[ok] = v[ok]
        chosen[ok] = w
        late = chosen <= 0  # the largest window so far where none passes yet
        best[late] = v[late]
        chosen[late] = -w
    return best, np.abs(chosen)


def _kinks(t: np.ndarray, x: np.ndarray, v: np.ndarray) -> list[int]:
    """Sample indices of the velocity steps: where the median speed of consecutive blocks
    changes by more than :data:`STEP_FACTOR`, placed at the breakpoint of the best
    two-line fit of x within two blocks of it, and kept when the two lines' slopes
    (fitted up to the neighbouring steps, at most 8 blocks) differ by that factor and by
    more than 5 standard errors."""
    n = x.size
    n_blocks = int(min(200, max(2, n // (4 * _WINDOW_MIN))))
    edges = np.linspace(0, n, n_blocks + 1).astype(np.int64)
    med = np.array([np.median(np.abs(v[a:b])) for a, b in zip(edges[:-1], edges[1:])])
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = med[1:] / med[:-1]
    jumps = np.flatnonzero((ratio > STEP_FACTOR) | (ratio < 1.0 / STEP_FACTOR)) + 1
    out: list[int] = []
    for j in jumps:
        lo, hi = int(edges[max(j - 2, 0)]), int(edges[min(j + 2, n_blocks)])
        best, where, fits = np.inf, -1, None
        for k in range(lo + 3, hi - 3):
            sse, pair = 0.0, []
            for a, b in ((lo, k), (k, hi)):
                coef, res, *_ = np.polyfit(t[a:b] - t[k], x[a:b], 1, full=True)
                sse += float(res[0]) if res.size else 0.0
                pair.append((coef[0], b - a, t[a:b]))
            if sse < best:
                best, where, fits = sse, k, pair
        if where <= 0 or fits is None:
            continue
        if not out or where - out[-1] >= 2 * _WINDOW_MIN:
            out.append(where)
    return _prune(t, x, out, 8 * int(edges[1] - edges[0]))


def _slope_and_se(t: np.ndarray, x: np.ndarray) -> tuple[float, float]:
    coef, res, *_ = np.polyfit(t - t.mean(), x, 1, full=True)
    dof = max(t.size - 2, 1)
    noise = np.sqrt(float(res[0]) / dof) if res.size else 0.0
    return float(coef[0]), noise / np.sqrt(float(np.sum((t - t.mean()) ** 2)))


def _prune(t: np.ndarray, x: np.ndarray, steps: list[int], reach: int) -> list[int]:
    """Drop steps whose lines, fitted between the neighbouring steps (at most `reach`
    samples), do not differ by STEP_FACTOR and 5 standard errors; until none is dropped."""
    steps = sorted(steps)
    changed = True
    while changed and steps:
        changed = False
        bounds = [0, *steps, x.size]
        for i, k in enumerate(steps):
            a, b = max(bounds[i], k - reach), min(bounds[i + 2], k + reach)
            if k - a < 3 or b - k < 3:
                continue
            s1, e1 = _slope_and_se(t[a:k], x[a:k])
            s2, e2 = _slope_and_se(t[k:b], x[k:b])
            ratio = abs(s2 / s1) if s1 != 0 else np.inf
            big = max(ratio, 1.0 / ratio if ratio > 0 else np.inf) >= STEP_FACTOR
            if not (big and abs(s2 - s1) >= 5 * np.hypot(e1, e2)):
                steps.pop(i)
                changed = True
                break
    return steps


def _adaptive(t, x, sigma, h):
    """Rule 4 for a one-direction test: per-sample windows that never straddle a velocity
    step (each stretch between steps is differentiated on its own, windows shifted inward
    at its ends). Returns (v, windows, steps)."""
    # the pilot's windows span at most two of _kinks' blocks, so a step is not smeared
    # over more blocks than the block-to-block ratio can see
    v, used = _adaptive_segment(t, x, sigma, h, widest=max(_WINDOW_MIN, 2 * (x.size // 200)))
    steps = [k for k in _kinks(t, x, v) if _WINDOW_MIN <= k <= x.size - _WINDOW_MIN]
    bounds = [0, *steps, x.size]
    # the stretches between the steps (the whole log without one), with the full ladder
    for a, b in zip(bounds[:-1], bounds[1:]):
        v[a:b], used[a:b] = _adaptive_segment(t[a:b], x[a:b], sigma[a:b], h)
    return v, used, steps


def estimate_velocity(
    t: np.ndarray, x: np.ndarray, window: int | float | None = None
) -> VelocityEstimate:
    """Differentiate position `x` [m] over time `t` [s] by the rule of the module docstring.

    Parameters
    ----------
    t : numpy.ndarray
        Strictly increasing times [s], at least 3.
    x : numpy.ndarray
        Position or displacement [m], same length.
    window : int, optional
        Regression window in samples (made odd, at least 3, at most the record),
        replacing the rule (``--velocity-window``).

    Returns
    -------
    VelocityEstimate
    """
    t = np.asarray(t, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    if t.ndim != 1 or t.shape != x.shape or t.size < 3:
        raise ValueError(f"expected two 1-D arrays of one length >= 3, got {t.shape}, {x.shape}")
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        step = np.diff(t)
        if not np.all(step > 0):
            raise ValueError("expected strictly increasing times")
        median = float(np.median(step))
        w, rule, h, sigma, speed, n_rev, one_way = _choose(t, x, window)
        uniform = bool(np.max(np.abs(step - median)) <= _UNIFORM_TOL * median)
        w_range, steps = (w, w), []
        if one_way and window is None and sigma > 0.0:
            v, used, steps = _adaptive(t, x, local_noise(x), h)
            w, w_range = int(np.median(used)) | 1, (int(used.min()), int(used.max()))
            rule = "noise" if w_range[1] > _WINDOW_MIN else "minimum"
        elif uniform:
            delta = (t[-1] - t[0]) / (t.size - 1)
            from scipy.signal import savgol_filter  # lazy: scipy.signal costs ~0.6 s to import

            v = savgol_filter(x, w, min(2, w - 1), deriv=1, delta=delta, mode="interp")
        else:
            v = _local_quadratic_slope(t, x, w)
        if one_way:
            s = 1.0 if x[-1] >= x[0] else -1.0
            v = s * np.maximum(s * v, 0.0)
    return VelocityEstimate(
        v=v,
        window=w,
        window_s=w * h,
        position_noise=sigma,
        resolution=float(slope_noise(sigma, h, w)),
        typical_speed=speed,
        reversals=n_rev,
        one_direction=one_way,
        rule=rule,
        window_range=w_range,
        velocity_steps=len(steps),
    )


def derive_velocity(t: np.ndarray, x: np.ndarray, window: int | float | None = None) -> np.ndarray:
    """Velocity [m/s] of position `x` [m] at times `t` [s]: :func:`estimate_velocity`'s ``v``."""
    return estimate_velocity(t, x, window).v
