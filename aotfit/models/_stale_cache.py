"""Imported first by :mod:`aotfit.models`: numba's caches of this package's kernels are
cleared when any of its sources changed since they were written (:mod:`aotfit.jitcache`)."""

from pathlib import Path

from aotfit.jitcache import guard

_HERE = Path(__file__).parent

#: True when this import removed stale caches (the kernels compile afresh once)
CLEARED = guard(_HERE, [_HERE])
