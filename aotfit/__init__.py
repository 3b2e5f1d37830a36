"""aotfit: friction-model identification from tribometer and shaker-rig logs.

The package face, for a notebook or a script (each name is imported on first use, so
``import aotfit`` and the command line stay fast)::

    from aotfit import read_log, fit, compare, explain, Database
    from aotfit.diagnose import diagnose     # diagnose and plan are also subpackages:
    from aotfit.plan import plan             # import the functions from them

``read_log``/``read_logs``/``ReadOptions`` (:mod:`aotfit.logs`), ``fit``
(:mod:`aotfit.identify`), ``compare``/``explain`` (:mod:`aotfit.diagnose`),
``Database`` (:mod:`aotfit.db`), ``parse_spec`` (:mod:`aotfit.models`).
"""

from __future__ import annotations

from aotfit.face import lazy_face

__version__ = "0.1.0"

#: name -> the module that defines it
_FACE = {
    "read_log": "aotfit.logs",
    "read_logs": "aotfit.logs",
    "ReadOptions": "aotfit.logs",
    "fit": "aotfit.identify",
    "compare": "aotfit.diagnose",
    "explain": "aotfit.diagnose",
    "Database": "aotfit.db",
    "parse_spec": "aotfit.models",
}

__all__ = ["__version__", *_FACE]


__getattr__, __dir__ = lazy_face("aotfit", _FACE, globals())
