"""The site's own middleware: a database outage as a clear, retryable answer instead of a 500 page; the
security headers of every response; sessions, users and messages kept off the paths a token opens."""
import logging
from collections.abc import Callable

from django.contrib.auth.middleware import AuthenticationMiddleware
from django.contrib.messages.middleware import MessageMiddleware
from django.contrib.sessions.middleware import SessionMiddleware
from django.db import InterfaceError, OperationalError
from django.http import HttpRequest, HttpResponse, JsonResponse
from django.http.response import HttpResponseBase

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


# Every script is a static file (data reaches them in JSON blocks, which CSP does not execute), so no
# inline script, handler or eval is ever allowed. Media, images and requests stay on this origin.
CONTENT_SECURITY_POLICY = "; ".join([
    "default-src 'self'",
    "script-src 'self'",
    "style-src 'self'",
    "img-src 'self' data:",
    "media-src 'self'",
    "font-src 'self'",
    "connect-src 'self'",
    "object-src 'none'",
    "base-uri 'none'",
    "form-action 'self'",
    "frame-ancestors 'none'",
])
# The statistics report (staff only) embeds matplotlib's SVG plots, which carry their own <style>.
REPORT_CONTENT_SECURITY_POLICY = CONTENT_SECURITY_POLICY.replace("style-src 'self'", "style-src 'self' 'unsafe-inline'")
# No rater needs a camera, a microphone, a location or a payment; video playback needs nothing here.
PERMISSIONS_POLICY = ", ".join(f"{feature}=()" for feature in (
    "accelerometer", "camera", "geolocation", "gyroscope", "magnetometer", "microphone", "payment", "usb",
    "display-capture", "midi", "serial", "hid", "bluetooth",
))


class SecurityHeadersMiddleware:
    """Content-Security-Policy and Permissions-Policy on every response (Referrer-Policy and the other
    standard headers come from Django's SecurityMiddleware). A view widens them only by marking its
    response: ``csp_inline_styles = True`` (the report's SVG plots), ``csp_connect = [origins]`` (the
    live head's WebSocket on daphne's port), ``csp_media_blob = True`` (a preview playing a local
    file), ``permissions_self = ["microphone"]`` (the live page, for this origin only)."""

    def __init__(self, get_response):
        self.get_response = get_response

    def __call__(self, request):
        response = self.get_response(request)
        policy = REPORT_CONTENT_SECURITY_POLICY if getattr(response, "csp_inline_styles", False) else CONTENT_SECURITY_POLICY
        connect = getattr(response, "csp_connect", None)
        if connect:
            policy = policy.replace("connect-src 'self'", " ".join(["connect-src 'self'", *connect]))
        if getattr(response, "csp_media_blob", False):
            policy = policy.replace("media-src 'self'", "media-src 'self' blob:")
        permissions = PERMISSIONS_POLICY
        for feature in getattr(response, "permissions_self", ()):
            permissions = permissions.replace(f"{feature}=()", f"{feature}=(self)")
        response.headers.setdefault("Content-Security-Policy", policy)
        response.headers.setdefault("Permissions-Policy", permissions)
        return response


# The paths whose own opaque id is the credential: a rater's pages and answers (/r/<token>/...), the stimuli
# (/m/<id>), and the framework floors that bench/bench_load.py compares them with (/bench/, mounted only for
# it). No view there reads a session, a user or a message (the study entry /s/ keeps its session).
TOKEN_PATHS = ("/r/", "/m/", "/bench/")


class _NotOnTokenPaths:
    """A Django middleware that steps aside on TOKEN_PATHS: the session store, the lazy user and the message
    storage each cost every rater request a little for nothing (bench/README.md). Subclasses of Django's
    own, so its checks (admin.E408-E410) still find them."""

    get_response: Callable[[HttpRequest], HttpResponseBase]

    def __call__(self, request: HttpRequest) -> HttpResponseBase:
        if request.path_info.startswith(TOKEN_PATHS):
            return self.get_response(request)
        return super().__call__(request)  # type: ignore[misc]


class SessionMiddlewareExceptTokenPaths(_NotOnTokenPaths, SessionMiddleware):
    pass


class AuthenticationMiddlewareExceptTokenPaths(_NotOnTokenPaths, AuthenticationMiddleware):
    pass


class MessageMiddlewareExceptTokenPaths(_NotOnTokenPaths, MessageMiddleware):
    pass
