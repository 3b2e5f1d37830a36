"""aotsim: axial drill-string simulation with a hydraulic oscillator.

The package face (each name is imported on first use)::

    from aotsim import load_case, run, combo_wob, sweep

``load_case`` (:mod:`aotsim.case`, the string model), ``run`` (:mod:`aotsim.solver`),
``combo_wob`` (:mod:`aotsim.field.combos`, ΔWOB per steel–fluid–rock combination),
``sweep``/``parse_vary`` (:mod:`aotsim.field.sweep`), ``read_sets``
(:mod:`aotsim.field.psets`), ``static_profile`` (:mod:`aotsim.hookload.static`).
"""

from __future__ import annotations

from aotfit.face import lazy_face

__version__ = "0.1.0"

#: name -> the module that defines it
_FACE = {
    "load_case": "aotsim.case",
    "run": "aotsim.solver",
    "combo_wob": "aotsim.field.combos",
    "sweep": "aotsim.field.sweep",
    "parse_vary": "aotsim.field.sweep",
    "read_sets": "aotsim.field.psets",
    "static_profile": "aotsim.hookload.static",
}

__all__ = ["__version__", *_FACE]


__getattr__, __dir__ = lazy_face("aotsim", _FACE, globals())
