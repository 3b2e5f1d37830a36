"""Imported first by :mod:`aotsim.solver`: numba's caches of the solver's kernels are
cleared when any source they are compiled from changed (:mod:`aotfit.jitcache`).

Those sources are this package's modules and :mod:`aotfit.models`' (the fast
elementary functions and friction kernels the sweeps inline).
"""

from pathlib import Path

import aotfit.models
from aotfit.jitcache import guard

_HERE = Path(__file__).parent

#: True when this import removed stale caches (the kernels compile afresh once)
CLEARED = guard(_HERE, [_HERE, Path(aotfit.models.__file__).parent])
