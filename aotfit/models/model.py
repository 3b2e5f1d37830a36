"""Model specs: parsing ``"stribeck+viscous"`` into a :class:`Model`, and user terms.

Grammar (whitespace ignored, names case-insensitive)::

    spec := term ("+" term)*
    term := NAME            NAME = [A-Za-z_][A-Za-z0-9_]*, a registered term

Rules: at most one level term (``coulomb`` is implied when none is named), at
most one dynamics term (static when none), no term twice, and no two terms that
share a parameter name. The canonical spec lists the terms by role (level,
modifiers, dynamics, additive) and then in registry order, so that
``"viscous+stribeck"`` and ``"stribeck+viscous"`` are the same model.
"""

from __future__ import annotations

import importlib.util
import re
import sys
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Mapping

import numpy as np

from aotfit.errors import ModelSpecError
from aotfit.models import engine, ratestate, reference
from aotfit.models.base import ParamSpec, Term
from aotfit.models.registry import get_term, register, sort_key
from aotfit.models.replicate import replicate_params

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


@dataclass(frozen=True)
class Model:
    """A composed friction model (immutable). Build it with :func:`parse_spec`.

    ``n_groups`` is the number of logs a model with the ``replicate`` term is
    bound to (:meth:`bound`); it sets how many level deviations it carries.
    ``limits`` are user bounds ``(name, lower, upper)`` that replace the terms' own
    (:meth:`with_bounds`, ``--bound``); they travel with the model through
    :meth:`plus` and :meth:`without`, also for a parameter a later term brings. The
    spec string does not carry them.
    """

    terms: tuple[Term, ...]
    n_groups: int = 0
    limits: tuple[tuple[str, float, float], ...] = ()

    # ------------------------------------------------------------------ description
    @property
    def spec(self) -> str:
        return "+".join(t.name for t in self.terms)

    def __str__(self) -> str:
        return self.spec

    @property
    def param_specs(self) -> tuple[ParamSpec, ...]:
        out: list[ParamSpec] = []
        for t in self.terms:
            out += replicate_params(self.n_groups) if t.name == "replicate" else t.params
        if not self.limits:
            return tuple(out)
        limits = {n: (lo, hi) for n, lo, hi in self.limits}
        specs = []
        for p in out:
            if p.name in limits:
                lo, hi = limits[p.name]
                p = replace(p, lower=lo, upper=hi, default=min(max(p.default, lo), hi))
            specs.append(p)
        return tuple(specs)

    @property
    def user_bounds(self) -> dict[str, tuple[float, float]]:
        """The user bounds of this model's own parameters (name -> (lower, upper))."""
        names = {p.name for t in self.terms for p in t.params}
        return {n: (lo, hi) for n, lo, hi in self.limits if n in names}

    def with_bounds(self, bounds: Mapping[str, tuple[float, float]] | None) -> "Model":
        """This model with user bounds (they replace earlier ones of the same names)."""
        if not bounds:
            return self
        merged = {n: (lo, hi) for n, lo, hi in self.limits}
        merged.update({str(n): (float(lo), float(hi)) for n, (lo, hi) in bounds.items()})
        return Model(self.terms, self.n_groups, tuple((n, *merged[n]) for n in sorted(merged)))

    def bound(self, n_groups: int) -> "Model":
        """This model for data from ``n_groups`` logs (only the replicate term cares)."""
        if not self.has("replicate") or n_groups == self.n_groups:
            return self
        return Model(self.terms, int(n_groups), self.limits)

    def _same_limits(self, other: "Model") -> "Model":
        return Model(other.terms, other.n_groups, self.limits) if self.limits else other

    def without(self, name: str) -> "Model":
        """This model without the term ``name`` (coulomb stands in for a removed level).

        Removing the rate-and-state law removes its companion terms with it."""
        drop = {name}
        if name in ratestate.LAWS:
            drop |= set(ratestate.COMPANIONS)
        smaller = _build([t for t in self.terms if t.name not in drop]).bound(self.n_groups)
        return self._same_limits(smaller)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.param_specs)

    @property
    def k(self) -> int:
        return len(self.param_specs)

    @property
    def level(self) -> Term:
        return next(t for t in self.terms if t.role == "level")

    @property
    def dynamics(self) -> Term | None:
        return next((t for t in self.terms if t.role == "dynamics"), None)

    @property
    def is_static(self) -> bool:
        return self.dynamics is None

    @property
    def builtin(self) -> bool:
        return all(t.builtin for t in self.terms)

    def has(self, name: str) -> bool:
        return any(t.name == name for t in self.terms)

    def defaults(self) -> dict[str, float]:
        return {p.name: p.default for p in self.param_specs}

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        ps = self.param_specs
        return np.array([p.lower for p in ps]), np.array([p.upper for p in ps])

    def random_values(self, rng: np.random.Generator) -> dict[str, float]:
        """Parameter values drawn uniformly within the bounds (log-uniformly on log scales)."""
        out = {}
        for p in self.param_specs:
            if p.log:
                out[p.name] = float(np.exp(rng.uniform(np.log(p.lower), np.log(p.upper))))
            else:
                out[p.name] = float(rng.uniform(p.lower, p.upper))
        return out

    def vector(self, values: Mapping[str, float] | np.ndarray) -> np.ndarray:
        """Parameter vector in the order of :attr:`names` (missing names take defaults)."""
        if isinstance(values, np.ndarray):
            if values.shape != (self.k,):
                raise ValueError(f"{self.spec}: expected {self.k} parameters, got {values.shape}")
            return values.astype(float)
        unknown = set(values) - set(self.names)
        if unknown:
            raise ValueError(f"{self.spec}: unknown parameters {sorted(unknown)}")
        d = self.defaults()
        d.update(values)
        return np.array([float(d[n]) for n in self.names])

    def as_dict(self, vector: np.ndarray) -> dict[str, float]:
        return {n: float(x) for n, x in zip(self.names, vector)}

    def plus(self, name: str) -> "Model":
        """This model with one more term (a level term replaces the current level)."""
        term = get_term(name)
        terms = [t for t in self.terms if not (term.role == "level" and t.role == "level")]
        if term.role == "dynamics":
            terms = [t for t in terms if t.role != "dynamics"]
        return self._same_limits(_build(terms + [term]).bound(self.n_groups))

    # ------------------------------------------------------------------ evaluation
    def _plan(self, steady: bool, per_normal: bool = False) -> tuple[np.ndarray, np.ndarray]:
        plan = np.zeros(engine.N_PLAN, dtype=np.int64)
        plan[engine.P_LEVEL] = engine.LEVEL_IDS[self.level.name]
        dyn = self.dynamics
        plan[engine.P_DYN] = engine.DYN_IDS[dyn.name] if dyn is not None else 0
        for t in self.terms:
            if t.name in engine.FLAG_TERMS:
                plan[engine.FLAG_TERMS[t.name]] = 1
        plan[engine.P_STEADY] = 1 if steady else 0
        plan[engine.P_PER_NORMAL] = 1 if per_normal else 0
        for name, law in ratestate.LAWS.items():
            if self.has(name):
                plan[engine.P_RS] = law
        if self.has("replicate"):
            plan[engine.P_REPL] = self.n_groups
        ix = np.zeros(len(engine.SLOTS), dtype=np.int64)
        for i, n in enumerate(self.names):
            if n in engine.SLOTS:  # rep_2 ... follow rep_1 in the parameter vector
                ix[engine.SLOTS.index(n)] = i
        return plan, ix

    def evaluate(
        self, values: Mapping[str, float] | np.ndarray, series: engine.Series
    ) -> np.ndarray:
        """Friction force (or coefficient) predicted for ``series``.

        Built-in models run on the fused numba kernel; models with user terms
        run on the numpy references.
        """
        p = self.vector(values)
        if not self.builtin:
            return reference.forward_reference(self.terms, self.as_dict(p), series)
        plan, ix = self._plan(series.steady, series.per_normal)
        out = np.empty(len(series))
        engine.forward(plan, ix, p, *series.kernel_arrays(), out)
        return out

    def evaluate_reference(self, values, series: engine.Series) -> np.ndarray:
        """Same as :meth:`evaluate`, through the readable numpy references."""
        return reference.forward_reference(self.terms, self.as_dict(self.vector(values)), series)

    def sse_batch(
        self, P: np.ndarray, series: engine.Series, y: np.ndarray, w: np.ndarray
    ) -> np.ndarray:
        """Σ (w·(F(p) - y))² for every row p of ``P`` (numba-parallel over rows)."""
        P = np.ascontiguousarray(P, dtype=float)
        out = np.empty(P.shape[0])
        if self.builtin:
            plan, ix = self._plan(series.steady, series.per_normal)
            kernel = (
                engine.sse_batch
                if P.shape[0] * len(series) >= engine.PARALLEL_MIN_WORK
                else engine.sse_batch_serial
            )
            kernel(plan, ix, P, *series.kernel_arrays(), y, w, out)
            return out
        for i, p in enumerate(P):
            with np.errstate(all="ignore"):
                r = w * (self.evaluate(p, series) - y)
                s = float(np.dot(r, r))
            out[i] = s if np.isfinite(s) else np.inf
        return out

    def to_dict(self) -> dict:
        return {"model": self.spec, "terms": [t.to_dict() for t in self.terms]}

    def check_data(self, series: engine.Series) -> None:
        """Refuse data from more logs than a replicate model is bound to."""
        if self.has("replicate") and series.n_groups > max(self.n_groups, 1):
            raise ValueError(
                f"{self.spec}: bound to {self.n_groups} logs, got data from {series.n_groups}"
            )


def _build(terms: list[Term]) -> Model:
    levels = [t for t in terms if t.role == "level"]
    if len(levels) > 1:
        raise ModelSpecError(
            "at most one level term is allowed, got " + " and ".join(t.name for t in levels)
        )
    dyns = [t for t in terms if t.role == "dynamics"]
    if len(dyns) > 1:
        raise ModelSpecError(
            "at most one dynamics term is allowed, got " + " and ".join(t.name for t in dyns)
        )
    if not levels:
        terms = [get_term("coulomb")] + terms
    names = {t.name for t in terms}
    lonely = [n for n in ratestate.COMPANIONS if n in names]
    if lonely and not names & set(ratestate.LAWS):
        raise ModelSpecError(
            f"{lonely[0]} extends a rate-and-state law: add rate_state or rate_state_slip"
        )
    seen: dict[str, str] = {}
    for t in terms:
        for n in t.param_names:
            if n in seen:
                raise ModelSpecError(f"terms {seen[n]} and {t.name} both define parameter {n!r}")
            seen[n] = t.name
    return Model(tuple(sorted(terms, key=sort_key)))


def parse_spec(spec: str | Model) -> Model:
    """Parse a model spec string such as ``"stribeck + viscous"``.

    Raises
    ------
    ModelSpecError
        On an empty spec, a malformed or unknown name, a repeated term, or a
        second level or dynamics term.
    """
    if isinstance(spec, Model):
        return spec
    if not isinstance(spec, str) or not spec.strip():
        raise ModelSpecError(
            "empty model spec; expected terms joined by '+', e.g. 'stribeck+viscous'"
        )
    names = [part.strip().lower() for part in spec.split("+")]
    terms: list[Term] = []
    for pos, name in enumerate(names):
        if not name:
            raise ModelSpecError(f"model spec {spec!r}: empty term at position {pos + 1}")
        if not _NAME.match(name):
            raise ModelSpecError(f"model spec {spec!r}: {name!r} is not a term name")
        term = get_term(name)
        if term in terms:
            raise ModelSpecError(f"model spec {spec!r}: term {name!r} appears twice")
        terms.append(term)
    return _build(terms)


def load_user_terms(path: str | Path) -> list[Term]:
    """Import a Python file that defines friction terms and register them.

    The file defines module-level :class:`~aotfit.models.base.Term` objects
    (or a list ``TERMS``); each is registered under its name. See
    ``docs/models.md`` for a worked example.
    """
    path = Path(path)
    if not path.is_file():
        raise ModelSpecError(f"{path}: no such terms file")
    mod_name = f"aotfit_user_terms_{abs(hash(str(path.resolve())))}"
    spec = importlib.util.spec_from_file_location(mod_name, path)
    if spec is None or spec.loader is None:
        raise ModelSpecError(f"{path}: cannot be imported as a Python file")
    module = importlib.util.module_from_spec(spec)
    sys.modules[mod_name] = module
    try:
        spec.loader.exec_module(module)
    except Exception as exc:  # the user's file: report, do not crash
        raise ModelSpecError(f"{path}: error while importing terms: {exc}") from exc
    found = list(getattr(module, "TERMS", []))
    found += [v for v in vars(module).values() if isinstance(v, Term) and v not in found]
    if not found:
        raise ModelSpecError(f"{path}: defines no Term objects")
    out = []
    for term in found:
        if term.builtin:
            raise ModelSpecError(f"{path}: user term {term.name!r} must not claim builtin=True")
        out.append(register(term, replace=term.name in _user_names))
        _user_names.add(term.name)
    return out


_user_names: set[str] = set()
