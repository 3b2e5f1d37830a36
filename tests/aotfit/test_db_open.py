"""Opening a database: what is refused, URLs and connection errors, migrating schema version 1.

``data/v1.sqlite`` and its exports were made by aotkit at 7181759, the last version
of the hand-written SQLite layer (``data/make_v1_fixture.py``): a lab's existing file.
"""

from __future__ import annotations

import shutil
import socket
import sqlite3
import threading
import time
from collections.abc import Callable
from pathlib import Path

import pytest
import sqlalchemy as sa

from aotfit.db import APPLICATION_ID, SCHEMA_VERSION, Database, redact
from aotfit.db import tables as t
from aotfit.db.backend import connect
from aotfit.db.target import parse_target
from aotfit.errors import DatabaseError
from tests.aotfit.dbcases import DATA, log_desc
from tests.dbtools import columns, dump, engine, execute, is_pg, set_schema_version

# ------------------------------------------------------------------ what opens


def test_new_sqlite_file_is_marked_and_in_wal_mode(tmp_path: Path) -> None:
    path = tmp_path / "new.sqlite"
    with Database(path):
        pass
    con = sqlite3.connect(path)
    assert con.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    assert con.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID
    assert con.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    con.close()
    with Database(path, create=False) as d:  # reopening keeps the data
        assert d.list_fits() == [] and d.migrated_from is None


def _holding_the_write_lock(path: Path) -> sqlite3.Connection:
    """A connection holding the write lock of a file still in rollback-journal mode
    (what a process that is creating the file holds)."""
    con = sqlite3.connect(path, isolation_level=None, check_same_thread=False)
    con.execute("BEGIN IMMEDIATE")
    con.execute("CREATE TABLE other (x)")
    return con


def test_wal_switch_waits_for_a_writer_of_a_rollback_journal_file(tmp_path: Path) -> None:
    """Processes racing to create one file: SQLite refuses the WAL switch at once there
    (no busy handler), so the backend retries it until its timeout."""
    path = tmp_path / "race.sqlite"
    holder = _holding_the_write_lock(path)
    # a busy handler of 60 s: had SQLite waited on it, the refusal would take a minute;
    # 10 s is a liveness bound only, far above a loaded machine's scheduling delays
    probe = sqlite3.connect(path, isolation_level=None, timeout=60)
    t0 = time.monotonic()
    with pytest.raises(sqlite3.OperationalError, match="locked"):
        probe.execute("PRAGMA journal_mode = WAL")  # the refusal, without waiting
    assert time.monotonic() - t0 < 10.0
    probe.close()
    b = connect(parse_target(str(path)), timeout=60)
    committed: list[float] = []

    def commit() -> None:
        holder.execute("COMMIT")
        committed.append(time.monotonic())

    try:
        release = threading.Timer(0.3, commit)
        release.start()
        b.set_wal()  # retried until the holder let go
        done = time.monotonic()
    finally:
        release.join()
        b.close()
        holder.close()
    # the order of events, not a duration: the switch returned after the commit
    assert committed and done >= committed[0], (committed, done)
    con = sqlite3.connect(path)
    assert con.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    con.close()


def test_wal_switch_gives_up_after_its_timeout(tmp_path: Path) -> None:
    path = tmp_path / "held.sqlite"
    holder = _holding_the_write_lock(path)
    b = connect(parse_target(str(path)), timeout=0.3)
    t0 = time.monotonic()
    try:
        with pytest.raises(
            DatabaseError, match=r"cannot switch .* to WAL mode: database is locked"
        ):
            b.set_wal()
    finally:
        b.close()
        holder.close()
    # it waited out about its timeout (its retries poll: 0.2 of the 0.3 s is the lower
    # bound; load only lengthens it), then gave up
    # rather than waiting on (30 s: a liveness bound, not a timing)
    assert 0.2 <= time.monotonic() - t0 < 30.0


def test_new_database_records_its_version(target: str) -> None:
    with Database(target) as d:
        assert d.migrated_from is None
    assert set(columns(target)) == set(t.TABLES)
    rows = dict(dump(target)["meta"])
    assert rows["schema_version"] == str(SCHEMA_VERSION)
    assert rows["created_by"].startswith("aotkit ")
    assert dump(target)["migrations"] == []


def test_newer_schema_version_is_refused(target: str) -> None:
    with Database(target) as d:
        d.add_log(log_desc("a"))
    newer = SCHEMA_VERSION + 97
    set_schema_version(target, newer)
    before = dump(target)
    with pytest.raises(DatabaseError, match=rf"schema version {newer}, newer .*upgrade aotkit$"):
        Database(target)
    assert dump(target) == before


def test_unknown_schema_version_is_refused(target: str) -> None:
    with Database(target):
        pass
    set_schema_version(target, 0)
    with pytest.raises(DatabaseError, match="unknown schema version 0"):
        Database(target)


def test_foreign_database_is_refused(target: str) -> None:
    if is_pg(target):
        execute(target, "CREATE TABLE fits (x integer)")
        noun = "a PostgreSQL database"
    else:
        con = sqlite3.connect(target)
        con.execute("CREATE TABLE fits (x)")
        con.commit()
        con.close()
        noun = "an SQLite file"
    before = dump(target)
    with pytest.raises(DatabaseError, match=rf"is {noun} but not an aotkit database.*fits\)$"):
        Database(target)
    assert dump(target) == before


def test_empty_database_without_create(target: str) -> None:
    if not is_pg(target):
        Path(target).write_bytes(b"")
    noun = "PostgreSQL database" if is_pg(target) else "SQLite file"
    with pytest.raises(DatabaseError, match=f"is an empty {noun}, not an aotkit database"):
        Database(target, create=False)
    with Database(target) as d:  # with create=True it is initialised
        assert d.list_logs() == []


def test_non_sqlite_file_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "notes.sqlite"
    text = "steel,fluid,rock\nG105,OBM,shale\n" * 20
    path.write_text(text)
    with pytest.raises(DatabaseError, match="not an aotkit database .SQLite says: file is not"):
        Database(path)
    assert path.read_text() == text  # untouched


def test_missing_file_without_create(tmp_path: Path) -> None:
    path = tmp_path / "missing.sqlite"
    with pytest.raises(DatabaseError, match="no database at"):
        Database(path, create=False)
    assert not path.exists()


def test_closed_database_raises(target: str) -> None:
    d = Database(target)
    d.close()
    d.close()  # idempotent
    assert d.closed
    with pytest.raises(DatabaseError, match="closed"):
        d.list_fits()


# --------------------------------------------------------- URLs and connecting


def test_paths_and_urls() -> None:
    assert parse_target("aotfit.sqlite").path == "aotfit.sqlite"
    assert parse_target("sqlite:///rel/x.sqlite").path == "rel/x.sqlite"
    assert parse_target("sqlite:////abs/x.sqlite").path == "/abs/x.sqlite"
    assert parse_target("sqlite://").memory
    pg = parse_target("postgres://lab:pw@db.example:5433/fits?sslmode=require")
    assert pg.backend == "postgresql" and pg.url.drivername == "postgresql+psycopg"
    assert pg.label == "postgres://lab:***@db.example:5433/fits?sslmode=require"
    assert parse_target("postgresql://lab@db/fits").label == "postgresql://lab@db/fits"
    assert redact("postgresql://u:s3cret@h/db and more") == "postgresql://u:***@h/db and more"


@pytest.mark.parametrize(
    "url,needle",
    [
        ("postgresql://lab:s3cret@host:notaport/db", "not a valid database URL"),
        ("postgresql://lab:s3cret@host:70000/db", "port 70000 out of range"),
        ("mysql://lab:s3cret@host/db", "unsupported database URL scheme 'mysql'"),
        ("postgresql+psycopg2://lab:s3cret@host/db", "through psycopg 3"),
        ("", "empty database name"),
    ],
)
def test_bad_url_is_one_line_without_the_password(url: str, needle: str) -> None:
    with pytest.raises(DatabaseError) as err:
        Database(url)
    msg = str(err.value)
    assert needle in msg and "s3cret" not in msg and "\n" not in msg


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_unreachable_server_is_one_line_without_the_password() -> None:
    port = _closed_port()
    with pytest.raises(DatabaseError) as err:
        Database(f"postgresql://lab:s3cret-pw@127.0.0.1:{port}/fits")
    msg = str(err.value)
    assert msg.startswith(f"cannot connect to postgresql://lab:***@127.0.0.1:{port}/fits: ")
    assert "refused" in msg and "s3cret" not in msg and "\n" not in msg


def test_refused_login_and_missing_database(pg_server) -> None:
    real = parse_target(pg_server.admin_url)
    wrong = pg_server.admin_url.replace(f":{real.password}@", ":wrong-s3cret@")
    with pytest.raises(DatabaseError, match="password authentication failed") as err:
        Database(wrong)
    assert "wrong-s3cret" not in str(err.value) and real.password not in str(err.value)
    with pytest.raises(DatabaseError, match='database "no_such_db" does not exist') as err:
        Database(pg_server.url_of("no_such_db"))
    assert real.password not in str(err.value) and "\n" not in str(err.value)
    missing = pg_server.test_url + "?options=-csearch_path%3Dno_such_schema"
    with pytest.raises(DatabaseError, match="no schema to work in"):
        Database(missing)


# ----------------------------------------------------------------- migrations


def _v1_copy(tmp_path: Path) -> Path:
    path = tmp_path / "v1.sqlite"
    shutil.copyfile(DATA / "v1.sqlite", path)
    return path


def test_v1_file_is_migrated_on_open(tmp_path: Path) -> None:
    path = _v1_copy(tmp_path)
    assert dump(path)["user_version"] == 1
    before = dump(path)
    with Database(path, create=False) as d:
        assert d.migrated_from == 1
        fits = d.list_fits()
        assert [f["level_kind"] for f in fits] == ["coefficient"] * 5
    after = dump(path)
    assert after["user_version"] == SCHEMA_VERSION
    assert after["logs"] == before["logs"] and after["fit_logs"] == before["fit_logs"]
    assert [row[:-1] for row in after["fits"]] == before["fits"]  # level_kind added last
    ((version, from_version, _, by, _),) = after["migrations"]
    assert (version, from_version) == (2, 1) and by.startswith("aotkit")
    assert dict(after["meta"])["schema_version"] == str(SCHEMA_VERSION)
    fresh = tmp_path / "fresh.sqlite"
    with Database(fresh):
        pass
    assert columns(path) == columns(fresh)  # migrated layout = new layout
    with Database(path) as d:
        assert d.migrated_from is None


def test_v1_file_is_refused_when_migration_is_off(tmp_path: Path) -> None:
    path = _v1_copy(tmp_path)
    before = dump(path)
    with pytest.raises(DatabaseError) as err:
        Database(path, migrate=False)
    assert str(err.value) == (
        f"{path} has schema version 1 (this aotkit uses version {SCHEMA_VERSION}); "
        f"migrate it with: aotfit db migrate --db {path}"
    )
    assert dump(path) == before


@pytest.mark.parametrize(
    "golden,kwargs",
    [
        ("v1_export.json", {}),
        ("v1_export_all.json", {"all_fits": True}),
        ("v1_export.csv", {"fmt": "csv", "all_fits": True}),
    ],
)
def test_export_of_a_v1_file_is_byte_for_byte_as_before(
    tmp_path: Path, golden: str, kwargs: dict
) -> None:
    with Database(_v1_copy(tmp_path), create=False) as d:
        text = d.export(**kwargs)
    assert text == (DATA / golden).read_text(encoding="utf-8")


def test_export_after_import_is_the_v1_export(new_target: Callable[[], str]) -> None:
    """Same fits on either backend: the export is the same bytes as aotkit 0.1.0's."""
    with Database(new_target()) as d:
        d.import_export(DATA / "v1_export_all.json")
        for golden, all_fits in (("v1_export_all.json", True), ("v1_export.json", False)):
            assert d.export(all_fits=all_fits) == (DATA / golden).read_text(encoding="utf-8")


def make_v1_postgres(url: str) -> None:
    """A PostgreSQL database as schema version 1 would have been, holding data/v1.sqlite."""
    with Database(url):
        pass
    src = sqlite3.connect(DATA / "v1.sqlite")
    eng = engine(url)
    try:
        with eng.begin() as conn:
            for table in (t.logs, t.fits, t.fit_logs):
                cur = src.execute(f"SELECT * FROM {table.name}")
                names = [c[0] for c in cur.description]
                rows = [dict(zip(names, r)) for r in cur.fetchall()]
                conn.execute(sa.insert(table), rows)
            for name in ("logs", "fits"):
                conn.exec_driver_sql(
                    f"SELECT setval(pg_get_serial_sequence('{name}', 'id'), "
                    f"(SELECT max(id) FROM {name}))"
                )
            conn.exec_driver_sql("ALTER TABLE fits DROP COLUMN level_kind")
            conn.exec_driver_sql("DROP TABLE migrations")
            conn.exec_driver_sql("UPDATE meta SET value = '1' WHERE key = 'schema_version'")
    finally:
        eng.dispose()
        src.close()


def test_v1_postgres_is_refused_then_migrated_on_request(pg_server) -> None:
    schema, url = pg_server.new_schema()
    try:
        make_v1_postgres(url)
        label = parse_target(url).label
        with pytest.raises(DatabaseError, match="schema version 1 .*aotfit db migrate --db") as e:
            Database(url)
        assert label in str(e.value) and parse_target(url).password not in str(e.value)
        with Database(url, migrate=True) as d:
            assert d.migrated_from == 1
            assert d.export(all_fits=True) == (DATA / "v1_export_all.json").read_text()
            d.add_log(log_desc("after-migration"))  # ids go on from the copied rows
        with Database(url) as d:
            assert d.migrated_from is None and len(d.list_logs()) == 6
        assert [r[:2] for r in dump(url)["migrations"]] == [(2, 1)]
    finally:
        pg_server.drop_schema(schema)
