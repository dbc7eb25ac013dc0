"""A per-address limit on study-link hits, kept in the database so every worker shares it.

Hits are counted per clock minute in one row per address, incremented and read back by one
``INSERT ... ON CONFLICT DO UPDATE ... RETURNING`` statement: atomic on SQLite (3.35+) and on
PostgreSQL alike, so N concurrent hits get N distinct counts and exactly the limit's worth pass.
"""
import ipaddress
import math
import os
import time

from django.conf import settings
from django.db import connection

from .models import EntryWindow

# The wall clock the windows are counted on; tests pin it so that none straddles a minute boundary.
clock = time.time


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


def _count_hit(address, minute):
    table = connection.ops.quote_name(EntryWindow._meta.db_table)
    with connection.cursor() as cursor:
        cursor.execute(
            f"INSERT INTO {table} (address, minute, hits) VALUES (%s, %s, 1) "
            f"ON CONFLICT (address, minute) DO UPDATE SET hits = {table}.hits + 1 RETURNING hits",
            [address, minute],
        )
        return cursor.fetchone()[0]


def allow_entry(request, now=None):
    """Count this hit; returns 0 when allowed, else the seconds until the address may try again."""
    now = clock() if now is None else now
    minute = int(now // 60)
    hits = _count_hit(client_address(request), minute)
    if hits == 1:  # the address's first hit this minute: drop rows of minutes that are over
        EntryWindow.objects.filter(minute__lt=minute).delete()
    if hits <= entries_per_minute():
        return 0
    return max(1, math.ceil((minute + 1) * 60 - now))
