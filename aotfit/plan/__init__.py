"""Experiment design: which new tribometer test would pin what the logs cannot.

``plan(model, logs, field_speed)`` fits the model, flags every parameter that is
unidentified or extrapolated at the field speed, and searches, for each, the cheapest
velocity-stage test whose Fisher information brings its relative standard error under
a target. ``plan_command(...)`` and ``plan_command_for_set(pset, ...)`` write the
``aotfit plan`` command line for other tools (aotsim, beside a flagged ΔWOB row).

Modules: :mod:`~aotfit.plan.information` (Fisher information, noise),
:mod:`~aotfit.plan.rig` (the rig read from the logs, stage grids),
:mod:`~aotfit.plan.search` (the design search), :mod:`~aotfit.plan.flags`
(unidentified, extrapolated), :mod:`~aotfit.plan.result` (:class:`Plan`),
:mod:`~aotfit.plan.planner` (the entry point), :mod:`~aotfit.plan.command`.
See ``docs/plan.md``.
"""

from aotfit.plan.command import plan_command, plan_command_for_set, speed_text
from aotfit.plan.planner import plan
from aotfit.plan.result import Design, ParamPlan, Plan, format_plan

__all__ = [
    "Design",
    "ParamPlan",
    "Plan",
    "format_plan",
    "plan",
    "plan_command",
    "plan_command_for_set",
    "speed_text",
]
