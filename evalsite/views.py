"""Project-level views: the health endpoint for load balancers and monitoring."""
import logging

from django.db import connection
from django.http import JsonResponse

from vpl.never_cache import never_cache

log = logging.getLogger(__name__)


@never_cache
def health(request):
    try:
        with connection.cursor() as cur:
            cur.execute("SELECT 1")
            cur.fetchone()
    except Exception as exc:  # any database failure means unhealthy, whatever the backend raises
        log.error("health check failed: %s", exc.__class__.__name__)
        return JsonResponse({"status": "error", "database": "unavailable"}, status=503)
    return JsonResponse({"status": "ok", "database": connection.vendor})
