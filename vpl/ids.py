"""Opaque ids: unguessable, URL-safe, and revealing nothing about what they name (blinding).

Every id the site hands out comes from :func:`opaque_id` and is stored in a 32-character column, so
:data:`OPAQUE_ID_RE` (the URL converter's pattern, and the check on ids that arrive in query strings)
accepts exactly that alphabet and at most that length.
"""
import re
import secrets

MAX_LENGTH = 32  # the CharField length every opaque-id column has
OPAQUE_ID_PATTERN = rf"[A-Za-z0-9_-]{{1,{MAX_LENGTH}}}"
OPAQUE_ID_RE = re.compile(OPAQUE_ID_PATTERN)


def opaque_id(nbytes: int = 16) -> str:
    """An unguessable URL-safe id (128 bits by default, 22 characters) that reveals nothing about what it names.
    Never starting with '-': a spreadsheet reads such a cell of an export as a formula (#NAME?), and a command
    line as an option (1 in 64 ids did; the first character is then one of 63, the rest as before)."""
    while True:
        token = secrets.token_urlsafe(nbytes)
        if not token.startswith("-"):
            return token


def is_opaque_id(value: str) -> bool:
    return bool(OPAQUE_ID_RE.fullmatch(value))
