"""The design search: the cheapest new test that brings a parameter under the target.

A design is n stages at distinct speeds V_1 < … < V_n from the speed grid
(:func:`aotfit.plan.rig.speed_grid`), all of one length T from the stage lengths
(:func:`aotfit.plan.rig.stage_lengths`), run as one new log. Every design with
n ≤ ``max_stages`` is evaluated (Σ_n C(G, n) speed sets × the lengths; 12 speeds and
4 stages are 793 sets). Its cost is the test time n·T. The plan for parameter j is
the cheapest design whose expected relative standard error of θ_j is at most the
target; among designs of equal cost, the one with the smallest expected error.

A design must also *measure* the parameter at speed when it is extrapolated at the
field speed: its fastest stage is then the fastest the rig may run up to the field
speed, min(V_field, max_speed), and the new log must pin the parameter to the target
on its own, the other parameters known: 1/√(I_new)_jj ≤ target·|θ_j| (``rel_own``).
A term already identified at low speed is thus measured again where the field uses
it (or as near as the rig allows), not merely inferred from the low-speed logs; one
stage cannot do it, since the new log's own level takes up what one speed shows.

The expected covariance of a design is (I_now + I_new)⁻¹, with I_new the Schur
complement of the summed stage blocks (:mod:`aotfit.plan.information`); the blocks
of every (speed, length) pair are computed once.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from aotfit.plan.information import StageBlocks, marginal_new, relative_stderr


@dataclass(frozen=True)
class Candidates:
    """Every design, as index arrays, and its expected relative standard errors."""

    speeds: tuple[float, ...]  # the grid [m/s]
    lengths: tuple[float, ...]  # [s]
    sets: list[tuple[int, ...]]  # speed indices of each speed set
    rel: np.ndarray  # (n_sets, n_lengths, k) expected relative standard errors
    cost: np.ndarray  # (n_sets, n_lengths) test time [s]
    rel_own: np.ndarray | None = None  # (n_sets, n_lengths, k) the new log's own (docstring)

    @property
    def n_designs(self) -> int:
        return int(self.cost.size)


def evaluate(
    blocks: dict[tuple[int, int], StageBlocks],
    speeds: tuple[float, ...],
    lengths: tuple[float, ...],
    info_now: np.ndarray,
    noise_var: float,
    x: np.ndarray,
    scale: np.ndarray,
    max_stages: int,
) -> Candidates:
    """Expected relative standard errors of every design (module docstring).

    ``blocks[(i, j)]`` are the blocks of a stage at ``speeds[i]`` lasting ``lengths[j]``
    per unit noise; ``noise_var`` is σ_w²·f_w of the new test.
    """
    G, L = len(speeds), len(lengths)
    sets = [c for n in range(1, max_stages + 1) for c in itertools.combinations(range(G), n)]
    A = np.array([[blocks[(i, j)].A for j in range(L)] for i in range(G)])  # G×L×k×k
    b = np.array([[blocks[(i, j)].b for j in range(L)] for i in range(G)])  # G×L×k
    c = np.array([[blocks[(i, j)].c for j in range(L)] for i in range(G)])  # G×L
    onehot = np.zeros((len(sets), G))
    for s, idx in enumerate(sets):
        onehot[s, list(idx)] = 1.0
    A_sum = np.einsum("sg,glij->slij", onehot, A)
    b_sum = np.einsum("sg,gli->sli", onehot, b)
    c_sum = onehot @ c
    new = marginal_new(A_sum, b_sum, c_sum) / noise_var
    rel = relative_stderr(info_now + new, x, scale)
    own = np.diagonal(new, axis1=-2, axis2=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel_own = np.where(own > 0, 1.0 / np.sqrt(np.where(own > 0, own, 1.0)), np.inf)
        rel_own = rel_own / np.where(x != 0, np.abs(x), np.nan)
    rel_own = np.where(np.isfinite(rel_own), rel_own, np.inf)
    n_stages = onehot.sum(axis=1)
    cost = n_stages[:, None] * np.asarray(lengths)[None, :]
    return Candidates(tuple(speeds), tuple(lengths), sets, rel, cost, rel_own)


@dataclass(frozen=True)
class Choice:
    """The design chosen for one parameter, or why none was."""

    speeds: tuple[float, ...] | None  # [m/s]
    stage_s: float | None
    rel_expected: float | None
    best_rel: float  # the smallest expected relative error any allowed design gives
    n_allowed: int  # designs that satisfy the speed requirement


def choose(cand: Candidates, j: int, target: float, must_reach: float | None) -> Choice:
    """The cheapest design that brings parameter ``j`` to ``target`` (module docstring)."""
    allowed = np.ones(cand.cost.shape, dtype=bool)
    if must_reach is not None:
        top = np.array([cand.speeds[s[-1]] for s in cand.sets])
        allowed &= (top >= must_reach * (1 - 1e-9))[:, None]
        if cand.rel_own is not None:
            allowed &= cand.rel_own[:, :, j] <= target
    rel = cand.rel[:, :, j]
    rel_ok = np.where(allowed, rel, np.inf)
    n_allowed = int(np.count_nonzero(allowed))
    best = float(np.min(rel_ok)) if rel_ok.size else float("inf")
    meets = rel_ok <= target
    if not np.any(meets):
        return Choice(None, None, None, best, n_allowed)
    cost = np.where(meets, cand.cost, np.inf)
    cheapest = np.min(cost)
    tie = np.where(cost <= cheapest * (1 + 1e-12), rel_ok, np.inf)
    s, length = np.unravel_index(int(np.argmin(tie)), tie.shape)
    speeds = tuple(cand.speeds[i] for i in cand.sets[s])
    return Choice(speeds, float(cand.lengths[length]), float(rel[s, length]), best, n_allowed)
