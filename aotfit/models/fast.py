"""Branch-free, vectorisable forms of friction laws for the drill-string solver.

The reference kernels in :mod:`aotfit.models.static` and
:mod:`aotfit.models.dynamic` call libm's ``exp``/``log`` and branch on the
input; inside a loop over thousands of nodes that keeps LLVM from emitting SIMD
code (libm has no vector variant on this platform: numba ships no SVML here).
This module holds drop-in replacements for the solver's hot loop:

* :func:`fast_exp` -- e^x by Cody-Waite range reduction x = n·ln2 + r,
  |r| ≤ ln2/2 (n rounded with the 1.5·2^52 "magic number", no floor or
  int/float conversion), a degree-7 Taylor polynomial (truncation < 2e-9
  relative) and 2^n built from the exponent bits; inputs are clamped to
  [-700, 700]; :func:`fast_exp_neg` the same for x ≤ 0 (one clamp).
  No division anywhere in the delta = 1 path: speed/v_s is computed as
  speed·(1/v_s), the reciprocal hoisted out of the solver's node loop.
* :func:`fast_log` -- ln x for x > 0 from the exponent bits and the mantissa
  m ∈ [√½, √2): ln m = 2·atanh(u), u = (m-1)/(m+1), |u| < 0.172, odd series to
  u^11 (truncation < 1e-10). Inputs ≤ 1e-300 are treated as 1e-300.
* :func:`stribeck1_mu_fast` -- the same for delta = 1 with a single fast exp
  (the solver picks it when delta == 1: half the cost);
* :func:`stribeck_mu_fast` -- mu_c + (mu_s - mu_c)·exp(-(|v|/v_s)^delta) from
  the two above; equals :func:`aotfit.models.static.stribeck_kernel` to better
  than 1e-8 relative (tested to 1e-6 in ``tests/aotsim/test_solver.py``).

Each function has a numba form (``@njit``, bit casts through an LLVM
intrinsic, inlined into the caller and compiled with FMA contraction) and a
numpy twin (``*_np``) that performs the same floating-point operations in the
same order, so the solver's numpy reference reproduces the
compiled kernel to round-off. The numpy twins of the Dahl and LuGre state
updates, :func:`dahl_step_np` and :func:`lugre_step_np`, are element-wise forms
of the reference kernels (same formulas) for whole node arrays.
"""

from __future__ import annotations


import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

JIT = dict(cache=True, nogil=True, error_model="numpy")
#: the hot-loop helpers are inlined at numba-IR level so LLVM sees one loop body
JIT_INLINE = dict(JIT, inline="always", fastmath={"contract"})

_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_LOG2E = 1.4426950408889634
_SQRT_HALF = 0.7071067811865476
_X_CLAMP = 700.0
_TINY = 1e-300
#: 1.5·2^52 + 1023: (x + it) - it rounds x to an integer (|x| < 2^51), and the
#: low mantissa bits of x + it hold that integer plus the exponent bias
_ROUND_MAGIC_BIASED = 6755399441055744.0 + 1023.0
# 1/k! for k = 2..7
_C2, _C3, _C4, _C5, _C6, _C7 = (
    1.0 / 2.0,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5040.0,
)


@intrinsic
def _i64_as_f64(typingctx, i):
    """Reinterpret the bits of an int64 as a float64 (LLVM bitcast, vectorisable)."""
    sig = types.float64(types.int64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return sig, codegen


@intrinsic
def _f64_as_i64(typingctx, x):
    """Reinterpret the bits of a float64 as an int64."""
    sig = types.int64(types.float64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return sig, codegen


@njit(**JIT_INLINE)
def _exp_reduced(x: float) -> float:
    """e^x for -700 ≤ x ≤ 700 (no clamping): Cody-Waite reduction and the polynomial.

    n = round(x·log2 e) by the "magic number" trick: adding 1.5·2^52 rounds to an
    integer in the last mantissa bits (one add and one subtract instead of floor and
    two int/float conversions, which is what the vectorised loop body spends its
    ports on); those low bits, shifted into the exponent field, give 2^n.
    """
    # the exponent bias 1023 rides along in the magic number: the low mantissa
    # bits of y hold n + 1023, shifted into the exponent field they give 2^n
    y = x * _LOG2E + _ROUND_MAGIC_BIASED
    n = y - _ROUND_MAGIC_BIASED
    r = (x - n * _LN2_HI) - n * _LN2_LO
    p = 1.0 + r * (1.0 + r * (_C2 + r * (_C3 + r * (_C4 + r * (_C5 + r * (_C6 + r * _C7))))))
    return p * _i64_as_f64(_f64_as_i64(y) << 52)


@njit(**JIT_INLINE)
def fast_exp(x: float) -> float:
    """e^x, relative error < 2e-9 for |x| ≤ 700 (x clamped to that range)."""
    x = x if x > -_X_CLAMP else -_X_CLAMP
    x = x if x < _X_CLAMP else _X_CLAMP
    return _exp_reduced(x)


@njit(**JIT_INLINE)
def fast_exp_neg(x: float) -> float:
    """e^x for x ≤ 0 (the Stribeck decay): only the lower clamp, a single vmaxpd."""
    x = x if x > -_X_CLAMP else -_X_CLAMP
    return _exp_reduced(x)


@njit(**JIT_INLINE)
def fast_log(x: float) -> float:
    """ln x for x > 0, absolute error < 1e-9 (x ≤ 1e-300 treated as 1e-300)."""
    x = x if x > _TINY else _TINY
    bits = _f64_as_i64(x)
    e = ((bits >> 52) & 0x7FF) - 1023
    m = _i64_as_f64((bits & 0x000FFFFFFFFFFFFF) | 0x3FF0000000000000)  # m in [1, 2)
    big = m > 2.0 * _SQRT_HALF
    m = m * 0.5 if big else m
    ef = float(e) + (1.0 if big else 0.0)
    u = (m - 1.0) / (m + 1.0)
    u2 = u * u
    s = u * (
        2.0
        + u2
        * (2.0 / 3.0 + u2 * (2.0 / 5.0 + u2 * (2.0 / 7.0 + u2 * (2.0 / 9.0 + u2 * (2.0 / 11.0)))))
    )
    return s + ef * _LN2_HI + ef * _LN2_LO


@njit(**JIT_INLINE)
def stribeck_mu_fast(speed: float, mu_c: float, mu_s: float, v_s: float, delta: float) -> float:
    """Branch-free Stribeck level mu_c + (mu_s - mu_c)·exp(-(speed/v_s)^delta); speed ≥ 0."""
    # speed·(1/v_s): the reciprocal is hoisted out of the node loop, a vdivpd per
    # node is not (the division alone cost ~0.2 ns per node-update)
    p = fast_exp(delta * fast_log(speed * (1.0 / v_s)))
    return mu_c + (mu_s - mu_c) * fast_exp_neg(-p)


@njit(**JIT_INLINE)
def stribeck1_mu_fast(speed: float, mu_c: float, mu_s: float, v_s: float) -> float:
    """Stribeck level for delta = 1: mu_c + (mu_s - mu_c)·exp(-speed/v_s), one fast exp."""
    # speed·(1/v_s) rather than speed/v_s: see stribeck_mu_fast
    return mu_c + (mu_s - mu_c) * fast_exp_neg(-(speed * (1.0 / v_s)))


# --------------------------------------------------------------------------- numpy twins
def fast_exp_np(x: np.ndarray) -> np.ndarray:
    """Numpy twin of :func:`fast_exp` (same operations, element-wise)."""
    x = np.minimum(np.maximum(np.asarray(x, dtype=float), -_X_CLAMP), _X_CLAMP)
    y = np.asarray(x * _LOG2E + _ROUND_MAGIC_BIASED, dtype=float)
    n = y - _ROUND_MAGIC_BIASED
    r = (x - n * _LN2_HI) - n * _LN2_LO
    p = 1.0 + r * (1.0 + r * (_C2 + r * (_C3 + r * (_C4 + r * (_C5 + r * (_C6 + r * _C7))))))
    scale = (y.view(np.int64) << 52).view(np.float64)
    return p * scale


def fast_log_np(x: np.ndarray) -> np.ndarray:
    """Numpy twin of :func:`fast_log`."""
    x = np.maximum(np.asarray(x, dtype=float), _TINY)
    bits = x.view(np.int64)
    e = ((bits >> 52) & 0x7FF) - 1023
    m = ((bits & 0x000FFFFFFFFFFFFF) | 0x3FF0000000000000).view(np.float64)
    big = m > 2.0 * _SQRT_HALF
    m = np.where(big, m * 0.5, m)
    ef = e.astype(float) + np.where(big, 1.0, 0.0)
    u = (m - 1.0) / (m + 1.0)
    u2 = u * u
    s = u * (
        2.0
        + u2
        * (2.0 / 3.0 + u2 * (2.0 / 5.0 + u2 * (2.0 / 7.0 + u2 * (2.0 / 9.0 + u2 * (2.0 / 11.0)))))
    )
    return s + ef * _LN2_HI + ef * _LN2_LO


def stribeck_mu_fast_np(
    speed: np.ndarray, mu_c: float, mu_s: float, v_s: float, delta: float
) -> np.ndarray:
    """Numpy twin of :func:`stribeck_mu_fast`."""
    p = fast_exp_np(delta * fast_log_np(np.asarray(speed, dtype=float) * (1.0 / v_s)))
    return mu_c + (mu_s - mu_c) * fast_exp_np(-p)


def stribeck1_mu_fast_np(speed: np.ndarray, mu_c: float, mu_s: float, v_s: float) -> np.ndarray:
    """Numpy twin of :func:`stribeck1_mu_fast`."""
    return mu_c + (mu_s - mu_c) * fast_exp_np(-(np.asarray(speed, dtype=float) * (1.0 / v_s)))


def dahl_step_np(
    force: np.ndarray, level: np.ndarray, dx: np.ndarray, sigma0: np.ndarray, alpha: float
) -> np.ndarray:
    """Element-wise :func:`aotfit.models.dynamic.dahl_step` for node arrays."""
    force = np.asarray(force, dtype=float)
    level = np.broadcast_to(np.asarray(level, dtype=float), force.shape)
    dx = np.broadcast_to(np.asarray(dx, dtype=float), force.shape)
    sigma0 = np.broadcast_to(np.asarray(sigma0, dtype=float), force.shape)
    act = (dx != 0.0) & (level > 0.0)
    out = force.copy()
    if not act.any():
        return out
    f, lv, d, s0 = force[act], level[act], dx[act], sigma0[act]
    s = np.where(d > 0.0, 1.0, -1.0)
    ls = lv * s
    u = 1.0 - f / ls
    xi = np.abs(d) * s0 / lv
    au = np.abs(u)
    if alpha == 1.0:
        au = au * np.exp(-xi)
    elif alpha < 1.0:
        w = au ** (1.0 - alpha) - (1.0 - alpha) * xi
        au = np.where(w > 0.0, np.maximum(w, 0.0) ** (1.0 / (1.0 - alpha)), 0.0)
    else:
        with np.errstate(divide="ignore"):
            w = au ** (1.0 - alpha) + (alpha - 1.0) * xi
            au = w ** (1.0 / (1.0 - alpha))
    u_new = np.where(u > 0.0, au, -au)
    res = ls * (1.0 - u_new)
    out[act] = np.where(u == 0.0, f, res)
    return out


def lugre_step_np(
    z: np.ndarray, level: np.ndarray, dx: np.ndarray, sigma0: np.ndarray
) -> np.ndarray:
    """Element-wise :func:`aotfit.models.dynamic.lugre_step` for node arrays."""
    z = np.asarray(z, dtype=float)
    level = np.broadcast_to(np.asarray(level, dtype=float), z.shape)
    dx = np.broadcast_to(np.asarray(dx, dtype=float), z.shape)
    sigma0 = np.broadcast_to(np.asarray(sigma0, dtype=float), z.shape)
    act = (dx != 0.0) & (level > 0.0)
    out = z.copy()
    lv, d, s0 = level[act], dx[act], sigma0[act]
    z_ss = np.where(d > 0.0, 1.0, -1.0) * lv / s0
    out[act] = z_ss + (z[act] - z_ss) * np.exp(-s0 * np.abs(d) / lv)
    return out


def lugre_force_np(
    z: np.ndarray, v: np.ndarray, level: np.ndarray, sigma0: np.ndarray, sigma1: np.ndarray
) -> np.ndarray:
    """Element-wise :func:`aotfit.models.dynamic.lugre_force` for node arrays."""
    level = np.asarray(level, dtype=float)
    pos = level > 0.0
    safe = np.where(pos, level, 1.0)
    zdot = np.where(pos, v - sigma0 * np.abs(v) * z / safe, 0.0)
    return sigma0 * z + sigma1 * zdot
