"""Tests of aotfit.jitcache: numba caches cleared when an inlined helper's source changes."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from aotfit.jitcache import STAMP, guard, sources_hash


def _tree(tmp_path: Path) -> tuple[Path, Path, Path]:
    pkg, dep = tmp_path / "pkg", tmp_path / "dep"
    for d in (pkg, dep, pkg / "__pycache__"):
        d.mkdir()
    (pkg / "kernels.py").write_text("def k(): pass\n")
    (dep / "fast.py").write_text("def f(): return 1\n")
    cache = pkg / "__pycache__"
    for name in ("kernels._kernel-1.py311.nbi", "kernels._kernel-1.py311.1.nbc", "kernels.pyc"):
        (cache / name).write_bytes(b"x")
    return pkg, dep, cache


def test_caches_go_when_a_dependency_changes_and_stay_otherwise(tmp_path):
    pkg, dep, cache = _tree(tmp_path)
    assert guard(pkg, [pkg, dep])  # no stamp yet: cleared once
    assert sorted(p.name for p in cache.iterdir()) == ["jit-sources.sha1", "kernels.pyc"]
    assert (cache / STAMP).read_text().strip() == sources_hash([pkg, dep])
    (cache / "kernels._kernel-1.py311.nbi").write_bytes(b"x")  # numba writes a new cache
    assert not guard(pkg, [pkg, dep])  # nothing changed: kept
    assert (cache / "kernels._kernel-1.py311.nbi").exists()
    (dep / "fast.py").write_text("def f(): return 2\n")  # the inlined helper is edited
    assert guard(pkg, [pkg, dep])
    assert not (cache / "kernels._kernel-1.py311.nbi").exists()
    assert (cache / "kernels.pyc").exists()  # Python's own caches are not numba's


def test_a_new_source_file_counts_as_a_change(tmp_path):
    pkg, dep, cache = _tree(tmp_path)
    guard(pkg, [pkg, dep])
    (dep / "more.py").write_text("X = 1\n")
    assert guard(pkg, [pkg, dep])


def test_missing_or_unwritable_folders_never_stop_an_import(tmp_path):
    assert guard(tmp_path / "nope" / "pkg", [tmp_path / "nope"]) is False


def test_the_packages_run_their_guard_on_import():
    import aotfit.models
    import aotsim.solver

    models = Path(aotfit.models.__file__).parent
    solver = Path(aotsim.solver.__file__).parent
    writable = [os.access(pkg, os.W_OK) for pkg in (models, solver)]
    if not any(writable):  # said, not silent: a read-only install has no stamp and no caches
        pytest.skip(f"read-only install ({models.parent}): no numba caches to guard")
    for (pkg, folders), ok in zip(((models, [models]), (solver, [solver, models])), writable):
        assert ok, f"{pkg} is read-only while the other package is not"
        stamp = pkg / "__pycache__" / STAMP
        assert stamp.read_text().strip() == sources_hash(folders)
