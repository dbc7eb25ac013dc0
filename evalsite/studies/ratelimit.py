"""A per-address limit on study-link hits, kept in the database so every worker shares it."""
import ipaddress
import os
from datetime import timedelta

from django.conf import settings
from django.utils import timezone

from .models import EntryAttempt

WINDOW = timedelta(minutes=1)


def entries_per_minute():
    return int(getattr(settings, "VPL_ENTRY_RATE_PER_MINUTE", os.environ.get("VPL_ENTRY_RATE_PER_MINUTE", 120)))


def trusted_proxies():
    return int(getattr(settings, "VPL_TRUSTED_PROXIES", os.environ.get("VPL_TRUSTED_PROXIES", 0)))


def client_address(request):
    """The rater's address: REMOTE_ADDR, or behind N trusted proxies (nginx) the N-th X-Forwarded-For
    entry from the right, the one the outermost trusted proxy saw (entries further left can be forged)."""
    address = request.META.get("REMOTE_ADDR") or "0.0.0.0"
    hops = trusted_proxies()
    forwarded = [a.strip() for a in request.META.get("HTTP_X_FORWARDED_FOR", "").split(",") if a.strip()]
    if hops and len(forwarded) >= hops:
        try:
            return str(ipaddress.ip_address(forwarded[-hops]))
        except ValueError:
            return address
    return address


def allow_entry(request):
    """Record this hit; False when its address already made the limit's worth in the last minute."""
    address = client_address(request)
    now = timezone.now()
    EntryAttempt.objects.filter(created__lt=now - WINDOW).delete()
    if EntryAttempt.objects.filter(address=address).count() >= entries_per_minute():
        return False
    EntryAttempt.objects.create(address=address)
    return True
