"""Errors a user can act on. The CLI prints their message and exits non-zero, no traceback."""

import errno
import sqlite3


class UserError(Exception):
    """Bad input from a person or a plugin: the message says what was wrong and what is right."""


def is_disk_full(error: BaseException) -> bool:
    """A write failed for want of space or quota: the user can free some and resume."""
    if isinstance(error, OSError):
        return error.errno in (errno.ENOSPC, errno.EDQUOT)
    # SQLite reports SQLITE_FULL as "database or disk is full".
    return isinstance(error, sqlite3.OperationalError) and "is full" in str(error)
