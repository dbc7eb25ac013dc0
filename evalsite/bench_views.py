"""The framework's floor for bench/bench_load.py: a view returning a constant and a view doing one INSERT,
served through the same middleware and WSGI server (deploy/web_server.py) as the rater pages.

Mounted only when VPL_BENCH_VIEWS is on (settings.BENCH_VIEWS); a deployment never serves them.
"""
from django.http import HttpResponse

from evalsite.studies.models import Invite
from vpl.never_cache import never_cache


@never_cache
def constant(request):
    return HttpResponse(b"ok", content_type="text/plain")


@never_cache
def insert(request, study_id):
    Invite.objects.create(study_id=study_id, note="bench floor")
    return HttpResponse(b"ok", content_type="text/plain")
