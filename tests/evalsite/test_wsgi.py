"""evalsite/wsgi.py: the application granian serves. A response that is not streamed is handed over as a
list of its whole body, closed (request_finished sent) once; a streamed one stays an iterable; importing
the module imports every view."""
import hashlib
import json
import subprocess
import sys
from pathlib import Path

import pytest
from django.core.signals import request_finished, request_started
from django.db import close_old_connections
from django.test import RequestFactory
from django.urls import reverse

from evalsite.wsgi import application
from stimuli.models import Stimulus, StimulusSet

pytestmark = pytest.mark.django_db
ROOT = Path(__file__).resolve().parents[2]


def call(path, **headers):
    """(statuses started, the body as returned, its bytes, request_finished sent before the server closes
    the body, and after)."""
    environ = RequestFactory()._base_environ(PATH_INFO=path, REQUEST_METHOD="GET", **headers)
    started = []
    finished = []

    def count(**kwargs):
        finished.append(1)

    # as Django's test client: the test's database connection must outlive the request
    request_started.disconnect(close_old_connections)
    request_finished.disconnect(close_old_connections)
    request_finished.connect(count)
    try:
        body = application(environ, lambda status, response_headers, exc_info=None: started.append(status))
        closed_on_return = len(finished)
        data = b"".join(body)
        if hasattr(body, "close"):   # what a server does with what it sent
            body.close()
    finally:
        request_finished.disconnect(count)
        request_started.connect(close_old_connections)
        request_finished.connect(close_old_connections)
    return started, body, data, closed_on_return, len(finished)


def test_a_page_is_one_list_of_its_whole_body_closed_once():
    started, body, data, closed, closed_in_the_end = call("/health/")
    assert started == ["200 OK"]
    assert type(body) is list and len(body) == 1
    assert json.loads(data)["status"] == "ok"
    assert closed == closed_in_the_end == 1   # a server never closes a list: the application did, once


def test_a_streamed_response_stays_an_iterable_the_server_closes(settings, tmp_path):
    settings.STIMULI_ROOT = tmp_path
    data = bytes(range(256)) * 400
    stimulus = Stimulus.objects.create(
        stimulus_set=StimulusSet.objects.create(name="t", corpus_id="c", seed=1), key="k", condition="jdbn3",
        speaker="Ses01F", sentence="s", emotion="neu", seed=1, duration=1.0,
        checksum=hashlib.sha256(data).hexdigest(), file_name="a.mp4")
    (tmp_path / "a.mp4").write_bytes(data)
    started, body, sent, closed, closed_in_the_end = call(reverse("stimulus_media", args=[stimulus.pk]))
    assert started == ["200 OK"]
    assert not isinstance(body, list) and getattr(body, "streaming", False)
    assert sent == data
    assert (closed, closed_in_the_end) == (0, 1)


def test_importing_the_application_imports_every_view():
    code = ("import sys, evalsite.wsgi; "
            "print(all(m in sys.modules for m in ('evalsite.analysis.views', 'evalsite.studies.rater_views')))")
    out = subprocess.run([sys.executable, "-W", "ignore", "-c", code], cwd=ROOT, capture_output=True, text=True,
                         env={"DJANGO_SETTINGS_MODULE": "evalsite.settings", "VPL_ALLOW_INSECURE_KEY": "1",
                              "PATH": "/usr/bin:/bin", "VPL_VAR": str(ROOT / "var")}, timeout=120)
    assert out.stdout.strip().splitlines()[-1] == "True", out.stderr[-2000:]
