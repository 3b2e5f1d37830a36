"""Several processes on one database (both backends): no write is lost, a killed one leaves none.

The writers are real processes (``python -c``) that wait for a "go" file, so that
their writes overlap.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from aotfit import synth
from aotfit.db import Database
from aotfit.errors import DatabaseError
from tests.aotfit.dbcases import DATA, sha
from tests.dbtools import dump

REPO = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}

PRELUDE = textwrap.dedent("""
    import hashlib, os, sys, time
    from aotfit.db import Database
    def sha(t): return hashlib.sha256(t.encode()).hexdigest()
    def log(name):
        return {"path": name, "sha256": sha(name), "kind": "tribometer", "steel": "G105",
                "fluid": "OBM", "rock": "shale", "replicate": 1, "n_rows": 10, "meta": {}}
    def fit(i, tag, logs):
        return {"model": "stribeck", "seed": i, "method": "lsq", "success": True,
                "params": {"mu_c": {"value": i / 100, "stderr": None}},
                "metrics": {"rmse": 0.1}, "options": {"writer": tag},
                "logs": [{k: v for k, v in d.items() if k != "meta"} for d in logs]}
    def wait_for(go):
        while not os.path.exists(go):
            time.sleep(0.005)
""")

WRITER = PRELUDE + textwrap.dedent("""
    target, tag, ready, go = sys.argv[1:5]
    with Database(target, timeout=60) as db:
        open(ready, "w").close()
        wait_for(go)
        for i in range(30):
            logs = [log("shared.csv"), log(f"{tag}-{i}.csv")]
            db.record_fit(fit(i, tag, logs), logs)
""")

OPENER = PRELUDE + textwrap.dedent("""
    target, ready, go = sys.argv[1:4]
    open(ready, "w").close()
    wait_for(go)
    with Database(target, timeout=60) as db:
        print(db.migrated_from)
""")

DOOMED = PRELUDE + textwrap.dedent("""
    target, ready = sys.argv[1:3]
    db = Database(target)
    with db.transaction():
        logs = [log("doomed.csv")]
        lid = db.add_log(logs[0])
        db.add_fit(fit(1, "doomed", logs), [lid])
        open(ready, "w").close()
        time.sleep(600)  # killed here, inside the write transaction
""")

FITTER = textwrap.dedent("""
    import os, sys, time
    from aotfit.cli import main
    target, shared, own, ready, go = sys.argv[1:6]
    def run(*args):
        # standalone_mode=False returns the exit code of an error (2) instead of raising
        try:
            code = main(["fit", shared, own, "--model", "coulomb", "--method", "lsq", *args],
                        standalone_mode=False)
        except SystemExit as exc:
            code = exc.code
        assert not code, f"aotfit fit exited with {code}"
    run("--no-db", "--json")  # compile the kernels before the race
    open(ready, "w").close()
    while not os.path.exists(go):
        time.sleep(0.005)
    for seed in range(8):
        run("--seed", str(seed), "--db", target, "--json")
""")


def _race(tmp_path: Path, script: str, argvs: list[list[str]]) -> list[str]:
    """Start one process per argv, release them together, return their stdouts."""
    go = tmp_path / "go"
    procs, readies = [], []
    for i, argv in enumerate(argvs):
        ready = tmp_path / f"ready-{i}"
        readies.append(ready)
        cmd = [sys.executable, "-c", script, *argv[:-1], str(ready), *argv[-1:]]
        procs.append(
            subprocess.Popen(
                cmd, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
            )
        )
    deadline = time.monotonic() + 120  # liveness: a process that never starts fails, slowly
    while not all(r.exists() for r in readies):
        assert time.monotonic() < deadline, "the processes did not start"
        assert all(p.poll() is None for p in procs), [p.communicate() for p in procs]
        time.sleep(0.01)
    go.touch()
    outs = []
    for p in procs:
        out, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
        outs.append(out)
    return outs


def test_two_processes_writing_at_once_lose_nothing(target: str, tmp_path: Path) -> None:
    with Database(target):
        pass
    go = str(tmp_path / "go")
    _race(tmp_path, WRITER, [[target, tag, go] for tag in "AB"])
    with Database(target) as d:
        fits = d.list_fits()
        assert len(fits) == 60
        got = sorted(
            (d.get_fit(f["id"])["options"]["writer"], d.get_fit(f["id"])["seed"]) for f in fits
        )
        assert got == sorted((tag, i) for tag in "AB" for i in range(30))
        logs = d.list_logs()
        assert len(logs) == 61  # the shared log stored once
        assert {lg["sha256"] for lg in logs if lg["n_fits"] == 60} == {sha("shared.csv")}
    assert len(dump(target)["fit_logs"]) == 120


def test_two_aotfit_fit_commands_at_once_lose_nothing(target: str, tmp_path: Path) -> None:
    """Acceptance: two concurrent writers x 8 fits each through `aotfit fit --db`."""
    meta = dict(steel="G105", fluid="OBM", rock="shale")
    paths = []
    for i, name in enumerate(("shared", "A", "B")):
        lg = synth.tribometer(
            "coulomb", dict(mu_c=0.2), seed=i, stage_duration=2.0, meta=meta | {"replicate": i + 1}
        )
        paths.append(str(synth.write(lg, tmp_path / f"{name}.csv")))
    go = str(tmp_path / "go")
    _race(tmp_path, FITTER, [[target, paths[0], own, go] for own in paths[1:]])
    with Database(target) as d:
        fits = d.list_fits()
        assert len(fits) == 16 and all(f["n_logs"] == 2 for f in fits)
        assert sorted(d.get_fit(f["id"])["seed"] for f in fits) == sorted(list(range(8)) * 2)
        assert sorted(lg["n_fits"] for lg in d.list_logs()) == [8, 8, 16]


def test_processes_racing_to_create_a_database(target: str, tmp_path: Path) -> None:
    go = str(tmp_path / "go")
    outs = _race(tmp_path, OPENER, [[target, go] for _ in range(4)])
    assert [o.strip() for o in outs] == ["None"] * 4
    assert dict(dump(target)["meta"])["schema_version"] == "2"


def test_processes_racing_to_migrate_a_v1_file(tmp_path: Path) -> None:
    path = tmp_path / "v1.sqlite"
    shutil.copyfile(DATA / "v1.sqlite", path)
    go = str(tmp_path / "go")
    outs = sorted(o.strip() for o in _race(tmp_path, OPENER, [[str(path), go] for _ in range(4)]))
    assert outs == ["1", "None", "None", "None"]  # one of them migrated it, once
    assert len(dump(path)["migrations"]) == 1


def test_a_writer_killed_inside_its_transaction_leaves_nothing(target: str, tmp_path: Path) -> None:
    with Database(target) as d:
        d.add_log({"path": "kept.csv", "sha256": sha("kept.csv"), "kind": "tribometer"})
    before = dump(target)
    ready = tmp_path / "ready"
    proc = subprocess.Popen(
        [sys.executable, "-c", DOOMED, target, str(ready)],
        env=ENV,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 60
        while not ready.exists():
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "the writer did not start"
            time.sleep(0.01)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.communicate(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    assert dump(target) == before  # the half-done transaction is gone
    # and its lock: the next writer gets in (a lock left behind would make this raise
    # DatabaseError after the 30 s timeout: the bound is the timeout, not a stopwatch)
    with Database(target, timeout=30) as d:
        d.add_log({"path": "next.csv", "sha256": sha("next.csv"), "kind": "tribometer"})
        assert [lg["path"] for lg in d.list_logs()] == ["kept.csv", "next.csv"]
        assert d.list_fits() == []


def test_busy_writer_times_out_with_one_line(target: str) -> None:
    with Database(target) as first, Database(target, timeout=0.2) as second:
        with first.transaction():
            first.add_log({"path": "a.csv", "sha256": sha("a"), "kind": "tribometer"})
            with pytest.raises(DatabaseError, match="cannot start a write transaction") as err:
                second.add_log({"path": "b.csv", "sha256": sha("b"), "kind": "tribometer"})
            assert "\n" not in str(err.value)
