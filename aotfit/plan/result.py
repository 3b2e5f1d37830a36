"""What a plan returns: :class:`Plan` (frozen) with one :class:`ParamPlan` per flagged parameter.

``to_dict()`` is the JSON of ``aotfit plan --json``; ``to_pandas()`` one row per flagged
parameter with units in the column names; ``_repr_html_`` that table in a notebook;
:func:`format_plan` the text table of the command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any


def _num(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


@dataclass(frozen=True)
class Design:
    """A proposed tribometer test: stages at ``speeds`` [m/s] with ``strokes`` [m], each
    ``stage_s`` [s] long, on the rig of the logs (rate, normal load).

    ``rel_stderr_expected`` assumes the new log is fitted with the old ones and its own
    friction level (the plan's information); ``rel_bias_unfitted_level`` is the relative
    bias a new-specimen level shift of one measured scatter causes when the fit shares
    the level instead (a model without ``replicate``).
    """

    speeds: tuple[float, ...]
    strokes: tuple[float, ...]  # [m], one per stage
    stage_s: float
    rel_stderr_expected: float
    stderr_expected: float
    covers_field_speed: bool
    rel_bias_unfitted_level: float | None = None
    notes: tuple[str, ...] = ()

    @property
    def test_s(self) -> float:
        """Total test time n·T [s]."""
        return len(self.speeds) * self.stage_s

    def to_dict(self) -> dict[str, Any]:
        return {
            "speeds_mm_s": [float(f"{1e3 * v:.6g}") for v in self.speeds],
            "stage_s": self.stage_s,
            "strokes_mm": [float(f"{1e3 * s:.4g}") for s in self.strokes],
            "rel_stderr_expected": self.rel_stderr_expected,
            "stderr_expected": self.stderr_expected,
            "n_stages": len(self.speeds),
            "test_s": self.test_s,
            "covers_field_speed": self.covers_field_speed,
            "rel_bias_unfitted_level": _num(self.rel_bias_unfitted_level),
            "notes": list(self.notes),
        }


@dataclass(frozen=True)
class ParamPlan:
    """One flagged parameter: where it stands, why it is flagged, the test that would pin it.

    ``plan`` is None when no design within the limits brings it under the target;
    ``reason`` then says why (and the best any design reaches).
    """

    name: str
    unit: str
    value: float
    stderr_now: float | None
    rel_stderr_now: float | None
    unidentified: bool
    extrapolated: bool
    why: tuple[str, ...]
    plan: Design | None
    reason: str | None = None
    share_at_field: float | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "unit": self.unit,
            "value": self.value,
            "stderr_now": _num(self.stderr_now),
            "rel_stderr_now": _num(self.rel_stderr_now),
            "unidentified": self.unidentified,
            "extrapolated": self.extrapolated,
            "share_at_field": self.share_at_field,
            "why": list(self.why),
            "plan": None if self.plan is None else self.plan.to_dict(),
            "reason": self.reason,
        }


@dataclass(frozen=True, eq=False)
class Plan:
    """The outcome of :func:`aotfit.plan.plan` (immutable); SI inside, units at ``to_dict``."""

    model: str
    field_speed: float  # [m/s]
    target: float
    max_speed: float  # [m/s]
    params: tuple[ParamPlan, ...]
    noise: dict[str, Any]
    rig: dict[str, Any]
    search: dict[str, Any]
    fitted_range: tuple[float | None, float | None]  # [m/s]
    fit: dict[str, Any]
    logs: tuple[str, ...]
    elapsed_s: float
    notes: tuple[str, ...] = field(default_factory=tuple)

    def to_dict(self) -> dict[str, Any]:
        lo, hi = self.fitted_range
        return {
            "params": [p.to_dict() for p in self.params],
            "model": self.model,
            "field_speed_mm_s": 1e3 * self.field_speed,
            "target": self.target,
            "max_speed_mm_s": 1e3 * self.max_speed,
            "fitted_range_mm_s": [
                None if lo is None else 1e3 * lo,
                None if hi is None else 1e3 * hi,
            ],
            "noise": dict(self.noise),
            "rig": dict(self.rig),
            "search": dict(self.search),
            "fit": dict(self.fit),
            "logs": list(self.logs),
            "notes": list(self.notes),
            "elapsed_s": self.elapsed_s,
        }

    def rows(self) -> list[dict[str, Any]]:
        out = []
        for p in self.params:
            d = p.plan
            out.append(
                {
                    "param": p.name,
                    "value": p.value,
                    "unit": p.unit,
                    "rel_stderr_now": p.rel_stderr_now,
                    "flag": ", ".join(
                        w
                        for w, on in (
                            ("unidentified", p.unidentified),
                            ("extrapolated", p.extrapolated),
                        )
                        if on
                    ),
                    "speeds [mm/s]": None
                    if d is None
                    else " ".join(f"{1e3 * v:g}" for v in d.speeds),
                    "stage [s]": None if d is None else d.stage_s,
                    "test [s]": None if d is None else d.test_s,
                    "rel_stderr_expected": None if d is None else d.rel_stderr_expected,
                }
            )
        return out

    def to_pandas(self):
        """One row per flagged parameter (units in the column names)."""
        import pandas as pd

        return pd.DataFrame(self.rows())

    def _repr_html_(self) -> str:
        return self.to_pandas().to_html(
            index=False, na_rep="none", float_format=lambda v: f"{v:.3g}"
        )


def _mm(v: float | None) -> float | None:
    return None if v is None else 1e3 * v


def _fmt(x: float | None, spec: str = ".3g") -> str:
    return "-" if x is None or not math.isfinite(x) else format(x, spec)


def format_plan(plan: Plan) -> str:
    """The text table of ``aotfit plan``, with the noise and rig the plan assumed."""
    lo, hi = plan.fitted_range
    lines = [
        f"model {plan.model}; field speed {1e3 * plan.field_speed:g} mm/s; target relative "
        f"stderr {plan.target:g}; rig top speed {1e3 * plan.max_speed:g} mm/s",
        f"fitted speeds {_fmt(_mm(lo))}–{_fmt(_mm(hi))} mm/s; "
        f"noise σ = {plan.noise['sigma']:.3g} (lag-1 ρ = {plan.noise['lag1']:.2f}, "
        f"n_eff = {plan.noise['n_eff']:.0f} of {plan.noise['n']}); new test: σ_w = "
        f"{plan.noise['sigma_within']:.3g}, ρ_w = {plan.noise['lag1_within']:.2f}",
    ]
    if not plan.params:
        lines.append(
            f"no parameter is unidentified or extrapolated at {1e3 * plan.field_speed:g} mm/s"
        )
        return "\n".join(lines + [f"note: {n}" for n in plan.notes])
    header = (
        "param",
        "value",
        "rel se now",
        "flag",
        "new test: speeds [mm/s]",
        "stage [s]",
        "rel se expected",
    )
    rows = []
    for p in plan.params:
        flag = "+".join(
            w
            for w, on in (("unidentified", p.unidentified), ("extrapolated", p.extrapolated))
            if on
        )
        d = p.plan
        rows.append(
            (
                p.name,
                f"{p.value:.4g} {p.unit}",
                _fmt(p.rel_stderr_now),
                flag,
                "none (below)" if d is None else " ".join(f"{1e3 * v:g}" for v in d.speeds),
                "-" if d is None else f"{d.stage_s:g}",
                "-" if d is None else _fmt(d.rel_stderr_expected),
            )
        )
    widths = [max(len(str(r[i])) for r in rows + [header]) for i in range(len(header))]
    lines.append("  ".join(h.ljust(w) for h, w in zip(header, widths)).rstrip())
    for r in rows:
        lines.append("  ".join(str(c).ljust(w) for c, w in zip(r, widths)).rstrip())
    for p in plan.params:
        for w in p.why:
            lines.append(f"{p.name}: {w}")
        if p.plan is None and p.reason:
            lines.append(f"{p.name}: no plan: {p.reason}")
        d = p.plan
        if d is not None:
            strokes = ", ".join(f"{1e3 * s:.3g}" for s in d.strokes)
            lines.append(
                f"{p.name}: new test {len(d.speeds)} × {d.stage_s:g} s = {d.test_s:g} s, strokes "
                f"{strokes} mm; expected stderr {d.stderr_expected:.3g} {p.unit} when the new log "
                "is fitted with these logs and its own level (model + replicate)"
            )
            if d.rel_bias_unfitted_level is not None:
                lines.append(
                    f"{p.name}: fitted sharing the level, a new specimen "
                    f"{100 * plan.noise['level_scatter']:.2g} % off in level (the logs' scatter) "
                    f"moves it by {d.rel_bias_unfitted_level:.2g} relative"
                )
            for n in d.notes:
                lines.append(f"{p.name}: {n}")
    lines += [f"note: {n}" for n in plan.notes]
    return "\n".join(lines)
