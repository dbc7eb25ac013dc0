"""The WSGI application granian serves (deploy/web_server.py)."""
import os
from collections.abc import Callable, Iterable
from typing import Any

from django.core.wsgi import get_wsgi_application
from django.urls import get_resolver

os.environ.setdefault("DJANGO_SETTINGS_MODULE", "evalsite.settings")
django_application = get_wsgi_application()
# Import every view now, as the worker starts: else the first request of each worker imports them (the
# statistics pull in scipy and matplotlib), 1-5 s on this project's two-core machines (4.6 s on 2026-12-21).
get_resolver().url_patterns


def application(environ: dict[str, Any], start_response: Callable[..., Any]) -> Iterable[bytes]:
    """Django's application, a response that is not streamed handed over as a list of its one body: granian
    sends a list in one call, where it pulls any other iterable a chunk at a time from its thread, taking
    the GIL for each (0.02 ms more CPU per request: bench/bench_wsgi_body.py). Streamed responses (the media) stay
    iterables; a list is closed here, as a server closes what it has sent (Django's request_finished)."""
    response = django_application(environ, start_response)
    if getattr(response, "streaming", True):
        return response
    try:
        return [response.content]
    finally:
        response.close()
