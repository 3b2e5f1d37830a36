"""One connection to a database and its transactions; what differs between SQLite and PostgreSQL.

:func:`connect` opens a :class:`Backend` for a :class:`~aotfit.db.target.Target`. Every
statement runs through :meth:`Backend.run` inside :meth:`Backend.transaction` (a write:
the writers' lock, then ``COMMIT`` or ``ROLLBACK``; nested blocks are savepoints) or
:meth:`Backend.snapshot` (a read that sees one consistent state).

The two backends differ only here:

========================  ===============================  ================================
                          SQLite (embedded)                PostgreSQL (psycopg 3)
========================  ===============================  ================================
writers                   ``BEGIN IMMEDIATE``: the file's  ``LOCK TABLE meta IN SHARE ROW
                          write lock, waiting up to        EXCLUSIVE MODE``, waiting up to
                          ``timeout`` (busy timeout)       ``timeout`` (``lock_timeout``)
readers                   ``BEGIN`` (deferred) in WAL      ``REPEATABLE READ READ ONLY``
                          mode: never blocked
version marks             ``PRAGMA application_id``,       ``meta`` rows only
                          ``user_version`` and ``meta``
creating / migrating      under the write lock             under ``pg_advisory_xact_lock``
========================  ===============================  ================================

Writers are serialised on both, so "look up, then insert" (log deduplication, the
import's "already there" check) is safe against concurrent writers.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import sqlalchemy as sa
from sqlalchemy.pool import NullPool

from ..errors import DatabaseError
from .tables import APPLICATION_ID, meta
from .target import POSTGRESQL, Target, scrub

_BEGIN_KEY = "aotfit_begin"
_CONNECT_TIMEOUT_S = 10
_LOCK_KEY = 0x414F544B  # pg_advisory_xact_lock key while creating or migrating a database


@dataclass(frozen=True)
class Header:
    """What a database says about itself before anything is written to it.

    Attributes
    ----------
    is_aotkit
        Whether it carries aotkit's mark (SQLite: ``application_id``; PostgreSQL: a
        ``meta`` table written by aotkit).
    version
        Its schema version (0 when unmarked).
    tables
        Its table names (in the current schema, for PostgreSQL).
    where
        What a message about a foreign database adds (SQLite: its ``application_id``;
        PostgreSQL: the schema).
    """

    is_aotkit: bool
    version: int
    tables: tuple[str, ...]
    where: str = ""

    @property
    def empty(self) -> bool:
        """Nothing there yet: a new file or an empty database/schema."""
        return not self.tables and not self.is_aotkit and self.version == 0


class Backend:
    """A connection to one database (use one per process or thread).

    Parameters
    ----------
    target
        Where the database is.
    timeout
        Seconds a writer waits for another writer's lock before giving up.
    """

    noun = "a database"
    """How messages call this kind of database ("an SQLite file", ...)."""
    empty_noun = "an empty database"
    """... and an empty one."""

    def __init__(self, target: Target, timeout: float) -> None:
        self.target = target
        self.label = target.label
        self.timeout = float(timeout)
        self.depth = 0
        self._engine = self._make_engine()
        try:
            self._conn: sa.Connection | None = self._engine.connect()
        except sa.exc.DBAPIError as exc:
            self._engine.dispose()
            raise DatabaseError(self._cannot_connect(exc)) from None

    # ------------------------------------------------------------ per backend

    def _make_engine(self) -> sa.Engine:
        raise NotImplementedError

    def _cannot_connect(self, exc: sa.exc.DBAPIError) -> str:
        return f"cannot open database {self.label}: {self.reason(exc)}"

    def _begin_write(self, conn: sa.Connection, *, exclusive: bool) -> sa.RootTransaction:
        raise NotImplementedError

    def _begin_read(self, conn: sa.Connection) -> sa.RootTransaction:
        raise NotImplementedError

    def header(self) -> Header:
        """Read the database's :class:`Header` (call it inside a transaction)."""
        raise NotImplementedError

    def set_version(self, version: int) -> None:
        """Write the schema version marks (inside a write transaction)."""
        raise NotImplementedError

    def before_create(self) -> None:
        """Settings made before the tables are created in an empty database."""

    def after_open(self) -> None:
        """Settings made once the database is known to be aotkit's (SQLite: WAL mode)."""

    # ----------------------------------------------------------------- common

    def reason(self, exc: BaseException) -> str:
        """The driver's one-line reason for ``exc``, without the password."""
        orig = getattr(exc, "orig", None) or exc
        return scrub(str(orig) or type(orig).__name__, self.target)

    @property
    def conn(self) -> sa.Connection:
        """The open connection."""
        if self._conn is None:
            raise DatabaseError(f"database {self.label} is closed")
        return self._conn

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` has been called."""
        return self._conn is None

    def close(self) -> None:
        """Close the connection (idempotent); an open transaction is rolled back."""
        if self._conn is not None:
            try:
                self._conn.close()
            finally:
                self._conn = None
                self._engine.dispose()

    def run(self, statement: Any, params: Any = None) -> sa.CursorResult[Any]:
        """Execute one statement inside the current transaction.

        Raises
        ------
        DatabaseError
            For any database error (the message names the database, never the password).
        """
        if self.depth == 0:
            raise DatabaseError(f"{self.label}: statement outside a transaction (a bug)")
        try:
            return self.conn.execute(statement, params)
        except sa.exc.DBAPIError as exc:
            raise DatabaseError(f"{self.label}: {self.reason(exc)}") from exc

    @contextlib.contextmanager
    def transaction(self, *, exclusive: bool = False) -> Iterator[None]:
        """A write transaction; nested calls become savepoints.

        Parameters
        ----------
        exclusive
            Also take the lock that creating or migrating a database needs (PostgreSQL:
            an advisory lock, since the ``meta`` table may not exist yet).

        Raises
        ------
        DatabaseError
            If the writers' lock cannot be had within ``timeout`` or the commit fails;
            nothing is written then.
        """
        conn = self.conn
        if self.depth > 0:
            savepoint = conn.begin_nested()
            self.depth += 1
            try:
                yield
            except BaseException:
                savepoint.rollback()
                raise
            else:
                savepoint.commit()
            finally:
                self.depth -= 1
            return
        try:
            tx = self._begin_write(conn, exclusive=exclusive)
        except sa.exc.DBAPIError as exc:
            self._reset(conn)
            raise DatabaseError(
                f"cannot start a write transaction on {self.label}: {self.reason(exc)}"
            ) from None
        self.depth = 1
        try:
            yield
        except BaseException:
            self.depth = 0
            self._rollback(tx)
            raise
        self.depth = 0
        try:
            tx.commit()
        except sa.exc.DBAPIError as exc:
            self._rollback(tx)
            raise DatabaseError(
                f"commit to {self.label} failed, nothing written: {self.reason(exc)}"
            ) from None

    @contextlib.contextmanager
    def snapshot(self) -> Iterator[None]:
        """Read inside one snapshot (or inside the open write transaction)."""
        if self.depth > 0:
            yield
            return
        conn = self.conn
        try:
            tx = self._begin_read(conn)
        except sa.exc.DBAPIError as exc:
            self._reset(conn)
            raise DatabaseError(f"cannot read {self.label}: {self.reason(exc)}") from None
        self.depth = 1
        try:
            yield
        finally:
            self.depth = 0
            self._rollback(tx)  # a read-only transaction: nothing to commit

    @staticmethod
    def _rollback(tx: sa.RootTransaction) -> None:
        with contextlib.suppress(sa.exc.DBAPIError):
            if tx.is_active:
                tx.rollback()

    @staticmethod
    def _reset(conn: sa.Connection) -> None:
        with contextlib.suppress(sa.exc.DBAPIError):
            conn.rollback()


class SqliteBackend(Backend):
    """An SQLite file: WAL mode, busy timeout, ``BEGIN IMMEDIATE`` for writers."""

    noun = "an SQLite file"
    empty_noun = "an empty SQLite file"

    def _make_engine(self) -> sa.Engine:
        engine = sa.create_engine(
            self.target.url, poolclass=NullPool, connect_args={"timeout": self.timeout}
        )
        busy_ms = int(self.timeout * 1000)

        @sa.event.listens_for(engine, "connect")
        def _on_connect(dbapi_conn: Any, _record: Any) -> None:
            dbapi_conn.isolation_level = None  # the driver issues no BEGIN of its own
            dbapi_conn.execute(f"PRAGMA busy_timeout = {busy_ms}")  # an int, not user text
            dbapi_conn.execute("PRAGMA foreign_keys = ON")

        @sa.event.listens_for(engine, "begin")
        def _on_begin(conn: sa.Connection) -> None:
            conn.exec_driver_sql(conn.info.pop(_BEGIN_KEY, "BEGIN"))

        return engine

    def _begin_write(self, conn: sa.Connection, *, exclusive: bool) -> sa.RootTransaction:
        conn.info[_BEGIN_KEY] = "BEGIN IMMEDIATE"
        return conn.begin()

    def _begin_read(self, conn: sa.Connection) -> sa.RootTransaction:
        conn.info[_BEGIN_KEY] = "BEGIN"
        return conn.begin()

    def header(self) -> Header:
        try:
            app_id = self.conn.exec_driver_sql("PRAGMA application_id").scalar_one()
            version = self.conn.exec_driver_sql("PRAGMA user_version").scalar_one()
            tables = self.conn.exec_driver_sql(
                "SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name"
            ).scalars()
            names = tuple(t for t in tables if not t.startswith("sqlite_"))
        except sa.exc.DBAPIError as exc:
            raise DatabaseError(
                f"{self.label} is not an aotkit database (SQLite says: {self.reason(exc)})"
            ) from None
        where = f"application_id {app_id:#x}, expected {APPLICATION_ID:#x}"
        return Header(app_id == APPLICATION_ID, int(version), names, where)

    def set_version(self, version: int) -> None:
        # PRAGMA values cannot be bound as parameters; both are integer constants.
        self.conn.exec_driver_sql(f"PRAGMA application_id = {int(APPLICATION_ID)}")
        self.conn.exec_driver_sql(f"PRAGMA user_version = {int(version)}")

    def before_create(self) -> None:
        self.after_open()

    def after_open(self) -> None:
        if not self.target.memory:
            self.set_wal()

    def set_wal(self) -> None:
        """Switch the file to WAL mode (outside any transaction), waiting up to ``timeout``.

        The switch needs the file's exclusive lock, and SQLite does not wait for it
        (no busy handler) while another connection holds the write lock of a file still
        in rollback-journal mode: it answers "database is locked" at once. That happens
        when processes race to create one file. So a locked or busy answer is retried,
        with a growing pause (5 ms … 100 ms), until ``timeout`` has passed.
        """
        raw = self.conn.connection.driver_connection
        deadline = time.monotonic() + self.timeout
        pause = 0.005
        while True:
            try:
                mode = raw.execute("PRAGMA journal_mode = WAL").fetchone()[0]
                break
            except Exception as exc:  # sqlite3.Error through the raw connection
                busy = any(w in str(exc).lower() for w in ("locked", "busy"))
                if not busy or time.monotonic() + pause > deadline:
                    raise DatabaseError(f"cannot switch {self.label} to WAL mode: {exc}") from None
                time.sleep(pause)
                pause = min(2.0 * pause, 0.1)
        if str(mode).lower() != "wal":
            raise DatabaseError(f"cannot switch {self.label} to WAL mode (journal mode {mode!r})")


class PostgresBackend(Backend):
    """A PostgreSQL database through psycopg 3: writers serialised on a table lock."""

    noun = "a PostgreSQL database"
    empty_noun = "an empty PostgreSQL database"

    def _make_engine(self) -> sa.Engine:
        args: dict[str, Any] = {"application_name": "aotkit"}
        if "connect_timeout" not in self.target.url.query:
            args["connect_timeout"] = _CONNECT_TIMEOUT_S
        return sa.create_engine(self.target.url, poolclass=NullPool, connect_args=args)

    def _cannot_connect(self, exc: sa.exc.DBAPIError) -> str:
        return f"cannot connect to {self.label}: {self.reason(exc)}"

    def _begin_write(self, conn: sa.Connection, *, exclusive: bool) -> sa.RootTransaction:
        conn.execution_options(isolation_level="READ COMMITTED")
        tx = conn.begin()
        try:
            conn.exec_driver_sql(f"SET LOCAL lock_timeout = {int(self.timeout * 1000)}")
            if exclusive:
                conn.exec_driver_sql(f"SELECT pg_advisory_xact_lock({_LOCK_KEY})")
            else:
                conn.exec_driver_sql("LOCK TABLE meta IN SHARE ROW EXCLUSIVE MODE")
        except BaseException:
            self._rollback(tx)
            raise
        return tx

    def _begin_read(self, conn: sa.Connection) -> sa.RootTransaction:
        conn.execution_options(isolation_level="REPEATABLE READ")
        tx = conn.begin()
        try:
            conn.exec_driver_sql("SET TRANSACTION READ ONLY")
        except BaseException:
            self._rollback(tx)
            raise
        return tx

    def header(self) -> Header:
        try:
            schema = self.conn.exec_driver_sql("SELECT current_schema()").scalar()
            names = tuple(sorted(sa.inspect(self.conn).get_table_names()))
            marks: dict[str, str] = {}
            if "meta" in names:
                rows = self.conn.execute(
                    sa.select(meta.c.key, meta.c.value).where(
                        meta.c.key.in_(("schema_version", "created_by"))
                    )
                )
                marks = {k: v for k, v in rows}
        except sa.exc.DBAPIError as exc:
            raise DatabaseError(f"cannot read {self.label}: {self.reason(exc)}") from None
        if schema is None:
            raise DatabaseError(
                f"{self.label}: no schema to work in (search_path names no existing schema)"
            )
        is_aotkit = marks.get("created_by", "").startswith("aotkit")
        try:
            version = int(marks.get("schema_version", "0"))
        except ValueError:
            version = -1
        return Header(is_aotkit, version if is_aotkit else 0, names, f"schema {schema}")

    def set_version(self, version: int) -> None:
        pass  # meta.schema_version is written by the caller, as for SQLite


def connect(target: Target, timeout: float) -> Backend:
    """Open a :class:`Backend` for ``target``.

    Raises
    ------
    DatabaseError
        If the file cannot be opened, or the server cannot be reached or refuses the
        login (one line, without the password).
    """
    cls = PostgresBackend if target.backend == POSTGRESQL else SqliteBackend
    return cls(target, timeout)
