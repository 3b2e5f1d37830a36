"""Clear numba's on-disk caches of a package when any of its sources changed.

numba keys a cached function (``cache=True``) on the modification time and size
of the file that defines it, and of that file only. The kernels here inline
helpers from other modules (``aotsim.solver.kernels._kernel`` inlines the
sweeps of ``levels.py``, ``dynamic_sweeps.py`` and the fast functions of
``aotfit/models/fast.py``), so after an edit of a helper alone the cached
kernel is still loaded and runs the old helper: wrong figures in a benchmark, or
wrong results, until the kernel's own file is touched.

:func:`guard` closes that hole for caches next to the sources (numba's default
for a writable checkout, editable installs included): it hashes the sources a
package's kernels are built from and, when the hash differs from the one stamped
in the package's ``__pycache__``, removes the ``*.nbi`` / ``*.nbc`` files there
before the kernels are imported, so they compile afresh once. An installed wheel
rewrites every file (new modification times), which numba's own check sees.
Errors (a read-only or missing folder) are ignored: the guard never stops an
import.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Iterable

__all__ = ["STAMP", "guard", "sources_hash"]

#: file in the package's ``__pycache__`` holding the hash of the sources
STAMP = "jit-sources.sha1"


def sources_hash(folders: Iterable[str | Path]) -> str:
    """SHA-1 over the names and contents of every ``*.py`` file in ``folders``."""
    h = hashlib.sha1()
    for folder in folders:
        for path in sorted(Path(folder).glob("*.py")):
            h.update(path.name.encode())
            h.update(path.read_bytes())
    return h.hexdigest()


def guard(package_dir: str | Path, folders: Iterable[str | Path]) -> bool:
    """Remove ``package_dir/__pycache__``'s numba caches if ``folders``' sources changed.

    Parameters
    ----------
    package_dir : the folder whose kernels are cached (its ``__pycache__``).
    folders : the folders whose ``*.py`` files those kernels are compiled from
        (``package_dir`` itself and every folder it inlines functions from).

    Returns
    -------
    bool
        True when caches were removed (the sources changed since the last stamp,
        or there was no stamp).
    """
    cache = Path(package_dir) / "__pycache__"
    try:
        digest = sources_hash(folders)
        stamp = cache / STAMP
        if stamp.is_file() and stamp.read_text().strip() == digest:
            return False
        cache.mkdir(exist_ok=True)  # numba would make it; the stamp goes in first
        for pattern in ("*.nbi", "*.nbc"):
            for f in cache.glob(pattern):
                f.unlink(missing_ok=True)
        tmp = cache / f"{STAMP}.{os.getpid()}"
        tmp.write_text(digest + "\n")
        os.replace(tmp, stamp)  # atomic: a concurrent import reads the old or the new
        return True
    except OSError:
        return False
