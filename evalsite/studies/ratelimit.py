"""A per-address limit on study-link hits, kept in the database so every worker shares it."""
import os
from datetime import timedelta

from django.conf import settings
from django.utils import timezone

from .models import EntryAttempt

WINDOW = timedelta(minutes=1)


def entries_per_minute():
    return int(getattr(settings, "VPL_ENTRY_RATE_PER_MINUTE", os.environ.get("VPL_ENTRY_RATE_PER_MINUTE", 120)))


def allow_entry(request):
    """Record this hit; False when its address already made the limit's worth in the last minute."""
    address = request.META.get("REMOTE_ADDR") or "0.0.0.0"
    now = timezone.now()
    EntryAttempt.objects.filter(created__lt=now - WINDOW).delete()
    if EntryAttempt.objects.filter(address=address).count() >= entries_per_minute():
        return False
    EntryAttempt.objects.create(address=address)
    return True
