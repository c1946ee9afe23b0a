"""The data dir's SQLite database: one connection helper and the schemas of its tables.

One file, ``<data dir>/breakline.sqlite3``, shared by the server processes
of a data dir (``breakline serve --workers N``): the surface records
(:mod:`breakline_api.store`), the product cache's index
(:mod:`breakline_api.products_cache`), the job queue and the liveness of the
processes (:mod:`breakline_api.jobs`), and the metrics of each process
(:mod:`breakline_api.metrics`). It runs in WAL mode, so readers never wait
for the writer; every connection is opened for one unit of work and closed
after it (a connection is not shared between threads).

Timestamps in the tables (``created``, ``started``, ``finished``) are
RFC 3339 text in UTC with microseconds (:func:`rfc3339_now`): they sort as
text in time order.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Iterator
from contextlib import closing, contextmanager
from datetime import UTC, datetime
from pathlib import Path

__all__ = ["DB_NAME", "JOBS", "MAX_INTEGER", "METRICS", "PRODUCTS", "SURFACES", "Database", "rfc3339", "rfc3339_now"]

#: the largest INTEGER SQLite binds (a signed 64-bit integer): the bound of
#: every number a request passes to a query (``offset``)
MAX_INTEGER = 2**63 - 1

#: the database's file name in the data dir
DB_NAME = "breakline.sqlite3"

#: one row per stored surface (see :class:`breakline_api.store.SurfaceRecord`)
SURFACES = """
CREATE TABLE IF NOT EXISTS surfaces (
    id TEXT PRIMARY KEY,
    name TEXT,
    created TEXT NOT NULL,
    crs TEXT,
    vertices INTEGER NOT NULL,
    triangles INTEGER NOT NULL,
    constrained_edges INTEGER NOT NULL,
    bbox TEXT,
    z_range TEXT,
    warnings TEXT NOT NULL,
    options TEXT NOT NULL,
    binary INTEGER NOT NULL,
    source_bytes INTEGER NOT NULL
);
CREATE INDEX IF NOT EXISTS surfaces_created ON surfaces (created, id);
"""

#: the job queue (one row per job) and the heartbeats of the processes that run jobs
JOBS = """
CREATE TABLE IF NOT EXISTS jobs (
    id TEXT PRIMARY KEY,
    type TEXT NOT NULL,
    surface TEXT,
    params TEXT NOT NULL,
    status TEXT NOT NULL,
    progress REAL NOT NULL,
    stage TEXT,
    created TEXT NOT NULL,
    started TEXT,
    finished TEXT,
    error TEXT,
    result TEXT,
    cancel_requested INTEGER NOT NULL DEFAULT 0,
    owner TEXT
);
CREATE INDEX IF NOT EXISTS jobs_status ON jobs (status, created);
CREATE TABLE IF NOT EXISTS job_processes (
    owner TEXT PRIMARY KEY,
    heartbeat REAL NOT NULL
);
"""

#: the product cache's index: one row per built product file (see :mod:`breakline_api.products_cache`)
PRODUCTS = """
CREATE TABLE IF NOT EXISTS products (
    key TEXT PRIMARY KEY,
    surface TEXT NOT NULL,
    kind TEXT NOT NULL,
    file TEXT NOT NULL,
    bytes INTEGER NOT NULL,
    etag TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS products_surface ON products (surface);
"""

#: each server process's cumulative metrics (one JSON row per process)
METRICS = """
CREATE TABLE IF NOT EXISTS metric_samples (
    owner TEXT PRIMARY KEY,
    updated REAL NOT NULL,
    data TEXT NOT NULL
);
"""


def rfc3339(t: datetime) -> str:
    """``t`` (aware) as the tables' timestamp text: RFC 3339, UTC, microseconds, ``Z``."""
    return t.astimezone(UTC).isoformat(timespec="microseconds").replace("+00:00", "Z")


def rfc3339_now() -> str:
    """The current time as the tables' timestamp text."""
    return rfc3339(datetime.now(UTC))


class Database:
    """The SQLite file ``path``: short-lived connections, one per unit of work.

    Args:
        path: the database file (created on first use).
        timeout: seconds a connection waits for another process's write
            lock before it fails with ``sqlite3.OperationalError``.
    """

    def __init__(self, path: Path, timeout: float = 30.0) -> None:
        self.path = Path(path)
        self.timeout = timeout

    @classmethod
    def in_dir(cls, data_dir: Path, timeout: float = 30.0) -> Database:
        """The database of a data dir (:data:`DB_NAME` in it)."""
        return cls(Path(data_dir) / DB_NAME, timeout)

    def with_timeout(self, timeout: float) -> Database:
        """The same file, waiting at most ``timeout`` seconds for a lock."""
        return Database(self.path, timeout)

    @contextmanager
    def transaction(self) -> Iterator[sqlite3.Connection]:
        """A connection whose statements form one transaction, committed at the end (rolled back on error)."""
        with closing(sqlite3.connect(self.path, timeout=self.timeout)) as conn, conn:
            yield conn

    @contextmanager
    def write(self) -> Iterator[sqlite3.Connection]:
        """One write transaction that holds the database's write lock from its start (``BEGIN IMMEDIATE``).

        What is read inside is still true when the transaction commits: no
        other process writes in between (a count and an insert, a claim).
        """
        with closing(sqlite3.connect(self.path, timeout=self.timeout, isolation_level=None)) as conn:
            conn.execute("BEGIN IMMEDIATE")
            try:
                yield conn
            except BaseException:
                conn.execute("ROLLBACK")
                raise
            conn.execute("COMMIT")

    def create(self, schema: str, wal: bool = True) -> None:
        """Create the tables of ``schema`` if missing; ``wal``: switch the file to WAL mode first."""
        with self.transaction() as db:
            if wal:
                db.execute("PRAGMA journal_mode=WAL")
            db.executescript(schema)

    def add_column(self, table: str, column: str, decl: str) -> None:
        """Add ``column`` to ``table`` of a database created before the column existed."""
        with self.transaction() as db:
            columns = {row[1] for row in db.execute(f"PRAGMA table_info({table})")}
            if column in columns:
                return
            try:
                db.execute(f"ALTER TABLE {table} ADD COLUMN {column} {decl}")
            except sqlite3.OperationalError:  # another process added it just now
                pass
