"""Django's CSRF form token for the trial pages, with its mask drawn from one read of the random source.

Django's ``get_token`` masks the cookie's secret with 32 characters, each drawn by ``secrets.choice``,
which reads ``os.urandom`` once per character: 47 us of a trial page that costs 1.4-3 ms on this
project's two-core machines. ``csrf_token`` draws the same mask (uniform over the same 62 characters, by
rejection of the bytes that would bias it) from one read and shifts the secret by it as Django does,
so CsrfViewMiddleware unmasks and checks the token as its own.

``get_token`` also sends the cookie again with every page, to renew its expiry (a year,
``CSRF_COOKIE_AGE``); formatting that Set-Cookie cost 0.1 ms a page, and a study lasts hours. The trial
pages leave the cookie as it is: a page whose request has no valid secret gets one, and its cookie, from
Django's own ``get_token``.
"""
import os
import re

from django.http import HttpRequest
from django.middleware.csrf import CSRF_ALLOWED_CHARS, CSRF_SECRET_LENGTH, get_token
from django.utils.safestring import SafeString

_CHARS = CSRF_ALLOWED_CHARS
_INDEX = {c: i for i, c in enumerate(_CHARS)}
_UNBIASED = 256 - 256 % len(_CHARS)   # bytes below this fall on each of the 62 characters equally often
_SECRET = re.compile(f"[{re.escape(_CHARS)}]{{{CSRF_SECRET_LENGTH}}}")


def _mask() -> list[int]:
    n = len(_CHARS)
    mask: list[int] = []
    while len(mask) < CSRF_SECRET_LENGTH:
        mask += [b % n for b in os.urandom(CSRF_SECRET_LENGTH + 8) if b < _UNBIASED]
    return mask[:CSRF_SECRET_LENGTH]


def csrf_token(request: HttpRequest) -> str:
    """A token as ``django.middleware.csrf.get_token`` returns it, for the secret the request's cookie
    holds (the cookie is not sent again); where it holds none, get_token's own (which sets the cookie)."""
    secret = request.META.get("CSRF_COOKIE")
    if not isinstance(secret, str) or not _SECRET.fullmatch(secret):
        return get_token(request)
    mask, n = _mask(), len(_CHARS)
    return "".join([_CHARS[m] for m in mask] + [_CHARS[(_INDEX[s] + m) % n] for s, m in zip(secret, mask)])


def csrf_input(request: HttpRequest) -> SafeString:
    """The form's hidden field, as Django's templates write ``csrf_input`` (the token is letters and digits:
    nothing in it to escape)."""
    return SafeString(f'<input type="hidden" name="csrfmiddlewaretoken" value="{csrf_token(request)}">')
