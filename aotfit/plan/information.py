"""Fisher information of a fitted friction model: on the fitted logs, and on a proposed stage.

Symbols: θ the model's parameters in SI (value coordinates, not the log10 the least
squares use), F(θ) the predicted friction force [N] (or coefficient), J = ∂F/∂θ the
Jacobian (central differences), r = F(θ̂) − y the residuals of the fit.

Information of the logs the fit saw (the "now" of a plan)::

    I_now = Jᵀ W² J / (s²·f),   s² = Σ (w·r)² / (n − k),   f = (1 + ρ) / (1 − ρ)

with W the fit's residual weights and ρ ≥ 0 the lag-1 autocorrelation of the residuals
within each log: exactly the covariance ``aotfit fit`` reports, inverted
(:mod:`aotfit.identify.refine`), so a plan starts from the standard errors the user sees.
f is the AR(1) variance factor: n correlated residuals carry the information of
n_eff = n·(1 − ρ)/(1 + ρ) independent ones.

Information of a new test. A new specimen never has quite the friction level of the
old ones (replicate scatter, a few per cent); a plan must not pretend that the new log's
level is known from the old logs. The new log therefore carries one nuisance parameter,
a level factor (1 + e) on the model's level term L(v) (as the ``replicate`` term
models it), whose Jacobian column is g = Σ_j θ_j ∂F/∂θ_j over the level term's
friction coefficients (exact for a level law homogeneous in them, as Coulomb and
Stribeck are). Its per-sample noise is the *within-log* noise of the fitted logs::

    r⊥ = r − P r,   P the projection on the columns of J and of one g per fitted log,
    σ_w² = |r⊥|² / (n − rank),   ρ_w = lag-1 autocorrelation of r⊥,  f_w = (1+ρ_w)/(1−ρ_w)

(a one-step Gauss–Newton refit with a free level per log: what is left is the noise a
log has about its own level). A proposed stage counts as its steady means, one per
sliding direction (:func:`stage_mean_blocks`). With the blocks A = JᵀJ, b = Jᵀg,
c = gᵀg of those means summed over the stages of a proposed test, the information
about θ once e is profiled out is the Schur complement::

    I_new = (A − b bᵀ / c) / (σ_w²·f_w)

and the expected covariance after the test is (I_now + I_new)⁻¹.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aotfit.identify.refine import lag1_autocorrelation
from aotfit.models import Model, Series

#: relative central-difference step of the Jacobian
REL_STEP = 1e-6


@dataclass(frozen=True)
class Noise:
    """The noise a plan assumes: of the fitted logs, and of a new test [N, or - for μ].

    ``sigma`` and ``lag1`` are the fit's (pooled residuals, level scatter between the
    logs included); ``sigma_within`` and ``lag1_within`` the residuals' about each log's
    own level (module docstring), the noise assumed for the new test. ``n_eff`` is
    n·(1 − ρ)/(1 + ρ) of the fitted samples; ``level_scatter`` the relative scatter of
    the logs' friction levels (:func:`within_noise`).
    """

    sigma: float
    lag1: float
    sigma_within: float
    lag1_within: float
    n: int
    n_eff: float
    level_scatter: float = 0.0

    @property
    def factor_within(self) -> float:
        """AR(1) variance factor (1 + ρ_w)/(1 − ρ_w) of the new test's noise."""
        return (1.0 + self.lag1_within) / (1.0 - self.lag1_within)

    def to_dict(self) -> dict[str, float]:
        return {
            "sigma": self.sigma,
            "lag1": self.lag1,
            "sigma_within": self.sigma_within,
            "lag1_within": self.lag1_within,
            "n": self.n,
            "n_eff": self.n_eff,
            "level_scatter": self.level_scatter,
        }


def steps(x: np.ndarray, lower: np.ndarray, upper: np.ndarray, span: np.ndarray) -> np.ndarray:
    """Central-difference step of every parameter: REL_STEP of its size (or of its box)."""
    h = REL_STEP * np.maximum(np.abs(x), 1e-3 * np.abs(span))
    h = np.where(h > 0, h, REL_STEP)
    return np.minimum(h, 0.5 * np.maximum(upper - lower, 2 * h))


def jacobian(
    model: Model, x: np.ndarray, series: Series, h: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> np.ndarray:
    """∂F/∂θ [unit of F per unit of θ], n × k, by central differences inside the bounds."""
    cols = []
    for i in range(len(x)):
        xp, xm = x.copy(), x.copy()
        xp[i] = min(x[i] + h[i], upper[i])
        xm[i] = max(x[i] - h[i], lower[i])
        with np.errstate(all="ignore"):
            d = (model.evaluate(xp, series) - model.evaluate(xm, series)) / (xp[i] - xm[i])
        cols.append(np.where(np.isfinite(d), d, 0.0))
    return np.column_stack(cols) if cols else np.zeros((len(series), 0))


def level_columns(model: Model) -> np.ndarray:
    """Which parameters scale the level term (its friction coefficients), as a mask."""
    level = {p.name for p in model.level.params if p.level_scaled}
    return np.array([n in level for n in model.names], dtype=bool)


def current_information(J: np.ndarray, r: np.ndarray, w: np.ndarray, k: int, lag1: float):
    """I_now = JᵀW²J/(s²·f) and s (module docstring); ``r`` unweighted residuals."""
    wr = w * r
    n = len(r)
    s2 = float(np.dot(wr, wr)) / max(n - k, 1)
    f = (1.0 + lag1) / (1.0 - lag1)
    WJ = w[:, None] * J
    return WJ.T @ WJ / (s2 * f), float(np.sqrt(s2))


def within_noise(
    J: np.ndarray,
    g: np.ndarray,
    r: np.ndarray,
    w: np.ndarray,
    groups: np.ndarray,
    starts: np.ndarray,
) -> tuple[float, float, float]:
    """σ_w, ρ_w and the logs' level scatter: one free level per log projected out (docstring).

    The level scatter [-] is the standard deviation (ddof 1) of the logs' fitted level
    deviations e_g (the coefficients of their g columns, about their mean); 0 for one log.
    """
    ids = np.unique(groups)
    cols = [J] + [np.where(groups == grp, g, 0.0)[:, None] for grp in ids]
    A = w[:, None] * np.column_stack(cols)
    wr = w * r
    coef, *_ = np.linalg.lstsq(A, -wr, rcond=None)
    rp = wr + A @ coef
    rank = int(np.linalg.matrix_rank(A))
    sigma = float(np.sqrt(np.dot(rp, rp) / max(len(r) - rank, 1)))
    e = coef[J.shape[1] :]
    scatter = float(np.std(e, ddof=1)) if len(e) > 1 else 0.0
    return sigma, lag1_autocorrelation(rp, starts), scatter


@dataclass(frozen=True)
class StageBlocks:
    """Information blocks of one stage per unit noise: A = JᵀJ (k×k), b = Jᵀg, c = gᵀg."""

    A: np.ndarray
    b: np.ndarray
    c: float


def stage_mean_blocks(J: np.ndarray, g: np.ndarray, direction: np.ndarray) -> StageBlocks:
    """Blocks of a stage's steady *means*, one per sliding direction d with n_d samples:
    A = Σ_d n_d·J̄_dᵀJ̄_d (J̄_d the mean Jacobian row), b and c alike.

    The mean of n_d samples has variance σ²·f/n_d, so it carries n_d times the information
    of one sample at J̄_d; what varies *within* a stage (the few per cent of speed ripple
    on the plateau) is not counted, only the contrast between stages and directions.
    """
    k = J.shape[1]
    A, b, c = np.zeros((k, k)), np.zeros(k), 0.0
    for d in (-1.0, 1.0):
        sel = direction == d
        n = int(np.count_nonzero(sel))
        if n == 0:
            continue
        jm, gm = J[sel].mean(axis=0), float(g[sel].mean())
        A += n * np.outer(jm, jm)
        b += n * jm * gm
        c += n * gm * gm
    return StageBlocks(A, b, c)


def marginal_new(A: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Schur complement A − b bᵀ/c (batched over leading axes; c = 0: no nuisance)."""
    c = np.asarray(c, dtype=float)
    safe = np.where(c > 0, c, 1.0)
    outer = b[..., :, None] * b[..., None, :] / safe[..., None, None]
    return A - np.where((c > 0)[..., None, None], outer, 0.0)


def relative_stderr(info: np.ndarray, x: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """√diag(I⁻¹)/|θ| for a batch of information matrices (… × k × k).

    The matrices are inverted in the coordinates θ/scale (scale = |θ|, or the
    parameter's box where θ = 0) for conditioning; a singular one (condition number
    ≥ 1e14 there) gives inf, as does θ = 0.
    """
    k = len(scale)
    flat = (info * scale[:, None] * scale[None, :]).reshape(-1, k, k)
    out = np.full((flat.shape[0], k), np.inf)
    finite = np.all(np.isfinite(flat), axis=(1, 2))
    cond = np.full(flat.shape[0], np.inf)
    if np.any(finite):
        cond[finite] = np.linalg.cond(flat[finite])
    ok = cond < 1e14
    if np.any(ok):
        var = np.diagonal(np.linalg.inv(flat[ok]), axis1=-2, axis2=-1)
        se = np.sqrt(np.clip(var, 0.0, None)) * scale
        size = np.abs(x)
        with np.errstate(divide="ignore", invalid="ignore"):
            out[ok] = np.where((var >= 0) & (size > 0), se / np.where(size > 0, size, 1.0), np.inf)
    return out.reshape(info.shape[:-1])


def stderr_from(info: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """√diag(I⁻¹) of one information matrix (inf where it is singular)."""
    M = info * scale[:, None] * scale[None, :]
    if not np.all(np.isfinite(M)) or np.linalg.cond(M) >= 1e14:
        return np.full(len(scale), np.inf)
    return np.sqrt(np.clip(np.diag(np.linalg.inv(M)), 0.0, None)) * scale
