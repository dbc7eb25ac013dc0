"""What a rater's browser may send, checked before anything reads the body: its size and its framing.

A middleware, placed before Django's CSRF check: that check parses a form or multipart body itself (to find
the token field), so a limit in the view came after a multipart upload of any size had been spooled to disk.
Within the limit Django keeps an uploaded part in memory (FILE_UPLOAD_MAX_MEMORY_SIZE is 2.5 MB). The answer
view takes JSON only (rater_views.rater_answer: a multipart answer's body was consumed by that parse, a 500).
"""
import os
from collections.abc import Callable

from django.conf import settings
from django.http import HttpRequest, JsonResponse
from django.http.response import HttpResponseBase

# An honest answer is a few kB (the page keeps at most 480 short log events); 64 KiB leaves room for
# that and refuses anything that only a script would send.
DEFAULT_MAX_BODY_BYTES = 64 * 1024
# The paths a rater POSTs to: consent, start, questions, continue, answers (evalsite/studies/urls.py).
RATER_PATHS = "/r/"


def max_body_bytes() -> int:
    return int(getattr(settings, "VPL_RATER_MAX_BODY_BYTES",
                       os.environ.get("VPL_RATER_MAX_BODY_BYTES", DEFAULT_MAX_BODY_BYTES)))


def body_problem(request: HttpRequest) -> tuple[int, str] | None:
    """(status, message) when the request's body must be refused unread, else None."""
    declared = request.META.get("CONTENT_LENGTH") or ""
    if not declared:
        if request.META.get("HTTP_TRANSFER_ENCODING"):
            # the server hands a chunked body over without its length, which Django then reads as empty
            return 411, "send the body with a Content-Length"
        declared = "0"
    if not declared.isdigit() or len(declared) > 12:
        return 400, "Content-Length must be a number of bytes"
    limit = max_body_bytes()
    if int(declared) > limit:
        return 413, f"the body is over {limit} bytes"
    return None


class RaterBodyMiddleware:
    """Refuses a rater POST's body before it is read: over the size limit (413), of a malformed length (400),
    chunked without a length (411)."""

    def __init__(self, get_response: Callable[[HttpRequest], HttpResponseBase]):
        self.get_response = get_response

    def __call__(self, request: HttpRequest) -> HttpResponseBase:
        if request.method != "GET" and request.path_info.startswith(RATER_PATHS):
            problem = body_problem(request)
            if problem:
                status, message = problem
                return JsonResponse({"ok": False, "error": message}, status=status)
        return self.get_response(request)
