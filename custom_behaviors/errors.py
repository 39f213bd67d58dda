"""Errors a user can act on. The CLI prints their message and exits non-zero, no traceback."""


class UserError(Exception):
    """Bad input from a person or a plugin: the message says what was wrong and what is right."""
