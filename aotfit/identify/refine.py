"""Local refinement: lmfit's bounded least squares, and the covariance of the optimum.

The least squares (scipy's trust-region reflective method through
``lmfit.minimize(method="least_squares")``) run on the internal variables of
the search space (log10 of log-scaled parameters). The covariance is
s²·(JᵀJ)⁻¹ with a central-difference Jacobian at the optimum, s² the reduced
chi-square; it is inflated by the AR(1) factor (1 + ρ)/(1 − ρ) when the
residuals have a positive lag-1 autocorrelation ρ (done by the caller).

BLAS runs on one thread meanwhile: the trust-region steps take the SVD of a
tall, thin Jacobian (thousands of samples × a few parameters), which threaded
OpenBLAS does several times slower than one thread (0.8 ms against 4.4 ms for
7 800 × 6 on this project's 2-core machines).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import lmfit  # at module level: a fit's elapsed_s measures the fit, not a first import
import numpy as np

from aotfit.data import FitData
from aotfit.identify.space import SearchSpace
from aotfit.models import Model


@dataclass(frozen=True)
class Refined:
    """One local refinement: the optimum, its weighted SSE and how it ended."""

    x: np.ndarray
    sse: float
    success: bool
    message: str
    nfev: int
    covariance: np.ndarray | None = None


def _residual_fn(model: Model, data: FitData, space: SearchSpace):
    series, y, w = data.series, data.y, data.w

    def residual(z: np.ndarray) -> np.ndarray:
        with np.errstate(all="ignore"):
            r = w * (model.evaluate(space.from_internal(z), series) - y)
        return np.where(np.isfinite(r), r, 1e30)

    return residual


def refine(
    model: Model,
    data: FitData,
    space: SearchSpace,
    start: np.ndarray,
    max_nfev: int,
    *,
    covariance: bool = True,
) -> Refined:
    """Least squares from ``start`` (values); with the covariance of the optimum if asked."""
    lo, hi = space.internal_bounds()
    z0 = space.to_internal(start)
    params = lmfit.Parameters()
    for i, name in enumerate(space.names):
        params.add(name, value=float(np.clip(z0[i], lo[i], hi[i])), min=lo[i], max=hi[i])
    residual = _residual_fn(model, data, space)

    def fcn(pars):
        return residual(np.array([pars[n].value for n in space.names]))

    from threadpoolctl import threadpool_limits

    with warnings.catch_warnings(), threadpool_limits(limits=1, user_api="blas"):
        # lmfit's own stderr estimate warns on singular covariances; ours is computed below
        warnings.simplefilter("ignore", RuntimeWarning)
        out = lmfit.minimize(fcn, params, method="least_squares", max_nfev=max_nfev, x_scale="jac")
        z = np.array([out.params[n].value for n in space.names])
        r0 = residual(z)
        sse = float(np.dot(r0, r0))
        nfev = int(out.nfev)
        cov = None
        if covariance:
            cov_z, n_jac = covariance_at(residual, z, r0, space)
            jac = np.where(space.log, space.from_internal(z) * math.log(10.0), 1.0)
            cov = cov_z * np.outer(jac, jac)
            nfev += n_jac
    return Refined(space.from_internal(z), sse, bool(out.success), str(out.message), nfev, cov)


def covariance_at(fun, z: np.ndarray, r0: np.ndarray, space: SearchSpace):
    """Covariance of the internal variables, s²·(JᵀJ)⁻¹, with a central-difference Jacobian.

    Directions the data do not constrain (singular values below 1e-9 of the
    largest) make the variance of every parameter taking part in them
    infinite, so that they are reported as not identifiable; the others come
    from the pseudo-inverse. Returns the covariance and the evaluations spent.
    """
    k, n = len(z), len(r0)
    lo, hi = space.internal_bounds()
    J = np.empty((n, k))
    for i in range(k):
        h = 1e-6 * max(abs(z[i]), 1e-3 * (hi[i] - lo[i]), 1e-12)
        zp, zm = z.copy(), z.copy()
        zp[i] = min(z[i] + h, hi[i])
        zm[i] = max(z[i] - h, lo[i])
        J[:, i] = (fun(zp) - fun(zm)) / (zp[i] - zm[i])
    dof = max(n - k, 1)
    s2 = float(np.dot(r0, r0)) / dof
    _, sv, Vt = np.linalg.svd(J, full_matrices=False)
    keep = sv > 1e-9 * (sv[0] if sv.size and sv[0] > 0 else 1.0)
    inv = (Vt[keep].T / sv[keep] ** 2) @ Vt[keep]
    cov = s2 * inv
    if not np.all(keep):
        null = np.any(np.abs(Vt[~keep]) > 1e-3, axis=0)
        cov[null, :] = np.nan
        cov[:, null] = np.nan
        cov[null, null] = np.inf
    return cov, 2 * k


def lag1_autocorrelation(r: np.ndarray, starts: np.ndarray) -> float:
    """Lag-1 autocorrelation ρ of the residuals within segments (0 for fewer than 3 samples).

    Correlated residuals (model misfit, replicate scatter, slow sensor drift)
    carry less information than their count suggests; the covariance is
    inflated by the AR(1) factor (1 + ρ)/(1 − ρ) when ρ > 0, so standard
    errors stay honest. White noise gives ρ ≈ 0 and leaves them unchanged.
    """
    num = den = 0.0
    for i in range(len(starts) - 1):
        seg = r[int(starts[i]) : int(starts[i + 1])]
        if len(seg) < 3:
            continue
        seg = seg - seg.mean()
        num += float(np.dot(seg[1:], seg[:-1]))
        den += float(np.dot(seg, seg))
    if den <= 0:
        return 0.0
    return float(np.clip(num / den, 0.0, 0.99))
