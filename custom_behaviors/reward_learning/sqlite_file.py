"""The SQLite habits both feedback stores share: how the file is opened, one write transaction,
closing.

Feedback is the most expensive data in the system, so every answer is committed in a
transaction of its own (WAL journal, synchronous=FULL): a process killed at any moment loses no
committed answer and leaves no half-written row. The scores and the preference queries live in
one file, so both stores open it the same way.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # typing.Self is 3.11+; the project supports 3.10
    from typing_extensions import Self


def connect(path: Path) -> sqlite3.Connection:
    """A connection in autocommit mode: every write runs in an explicit transaction."""
    return sqlite3.connect(path, isolation_level=None)


def set_pragmas(conn: sqlite3.Connection) -> None:
    for pragma in ("journal_mode=WAL", "synchronous=FULL", "foreign_keys=ON", "busy_timeout=5000"):
        conn.execute(f"PRAGMA {pragma}")


def run_script(conn: sqlite3.Connection, schema: str) -> None:
    """Run the `;`-separated statements of `schema` (inside the caller's transaction)."""
    for statement in schema.split(";"):
        if statement.strip():
            conn.execute(statement)


class SqliteFile:
    """A store over one connection, `_conn`; a context manager that closes it."""

    _conn: sqlite3.Connection

    @contextmanager
    def _transaction(self) -> Iterator[None]:
        # IMMEDIATE takes the write lock up front, so checks and writes see one state.
        self._conn.execute("BEGIN IMMEDIATE")
        try:
            yield
        except BaseException:
            self._conn.execute("ROLLBACK")
            raise
        self._conn.execute("COMMIT")

    def close(self) -> None:
        """Close the file; every committed answer is already on disk."""
        self._conn.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()
