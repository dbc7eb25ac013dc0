"""Turn a database outage into a clear, retryable answer instead of a 500 page."""
import logging

from django.db import InterfaceError, OperationalError
from django.http import HttpResponse, JsonResponse

log = logging.getLogger(__name__)

MESSAGE = "The server is busy for a moment. Nothing you answered is lost; please try again in a few seconds."


class DatabaseUnavailableMiddleware:
    """A locked or unreachable database answers 503 with Retry-After.

    The trial page's script retries 5xx answers with the same idempotency key, so the rater's answer
    is stored exactly once when the database is back. Integrity errors are not caught here: they are
    real conflicts that the views answer themselves.
    """

    def __init__(self, get_response):
        self.get_response = get_response

    def __call__(self, request):
        return self.get_response(request)

    def process_exception(self, request, exception):
        if not isinstance(exception, (OperationalError, InterfaceError)):
            return None
        log.warning("database unavailable on %s: %s", request.path, exception.__class__.__name__)
        if "application/json" in request.headers.get("Content-Type", "") or request.path.endswith("/answer"):
            response = JsonResponse({"error": MESSAGE, "retry": True}, status=503)
        else:
            response = HttpResponse(MESSAGE, status=503, content_type="text/plain; charset=utf-8")
        response["Retry-After"] = "2"
        return response
