"""Size caps on what a rater's browser sends: per log event, per answer, per rater, per request body."""
import json
import uuid

import pytest
from django.urls import reverse

from evalsite.studies import answers
from evalsite.studies.assignment import next_trial
from evalsite.studies.models import Response

from .factories import answer, enter, make_study, to_trials


@pytest.fixture
def rater(client, small_set):
    _, rater = enter(client, make_study(small_set, practice=0, instructed_per_session=0, repeats=0))
    return to_trials(client, rater)


def test_an_event_over_512_bytes_is_refused_naming_it(client, rater):
    event = {"t": 1, "type": "play", **{f"k{i}": "x" * 50 for i in range(10)}}  # 12 keys, ~640 bytes
    r = answer(client, next_trial(rater), log=[{"t": 0, "type": "play"}, event])
    assert r.status_code == 400 and r.json()["error"].startswith("log[1]") and "512" in r.json()["error"]


def test_a_long_string_or_too_many_fields_in_an_event_is_refused(client, rater):
    for event in ({"t": 1, "type": "x" * 201}, {f"k{i}": 1 for i in range(13)}, {"k" * 33: 1}):
        r = answer(client, next_trial(rater), log=[event])
        assert r.status_code == 400 and r.json()["error"].startswith("log[0]"), event


def test_an_answer_whose_log_is_over_48_kib_is_refused(client, rater):
    event = {"t": 123456, "type": "timeupdate", "video": "main", "note": "y" * 60}  # ~100 bytes
    log = [event] * 495
    assert len(json.dumps(log)) > answers.MAX_LOG_BYTES
    r = answer(client, next_trial(rater), log=log)
    assert r.status_code == 400 and r.json()["error"].startswith("log:") and str(answers.MAX_LOG_BYTES) in r.json()["error"]


def test_a_1_mb_body_is_refused_with_413_before_it_is_read(client, rater):
    trial = next_trial(rater)
    body = json.dumps({"key": str(uuid.uuid4()), "played_to_end": True, "score": 2, "log": [{"m": "z" * 100}] * 10000})
    assert len(body) > 10 ** 6
    r = client.post(reverse("rater_answer", args=[rater.token, trial.pk]), body, content_type="application/json")
    assert r.status_code == 413
    assert not Response.objects.filter(trial=trial).exists()
    big_form = client.post(reverse("rater_consent", args=[rater.token]), {"agree": "yes", "pad": "p" * 70000})
    assert big_form.status_code == 413


def test_past_the_per_rater_cap_answers_are_stored_with_the_log_dropped(client, rater, monkeypatch):
    log = [{"t": i, "type": "timeupdate", "video": "main"} for i in range(40)]
    size = len(json.dumps(log))
    monkeypatch.setattr(answers, "MAX_RATER_LOG_BYTES", 2 * size + 10)
    stored = []
    for _ in range(3):
        trial = next_trial(rater)
        assert answer(client, trial, log=log).status_code == 201
        stored.append(Response.objects.get(trial=trial).log)
    assert stored[0] == log and stored[1] == log
    assert stored[2] == [{"type": "log_dropped", "events": 40, "bytes": size}]
    rater.refresh_from_db()
    assert rater.log_bytes == 2 * size + len(json.dumps(stored[2]))


def test_multipart_chunked_and_oversized_bodies_are_refused_before_the_csrf_check_reads_them(rater, small_set):
    """A multipart answer once reached the view with its body already parsed by the CSRF check (a 500), and a
    multipart upload of any size was spooled to disk before the view's 413 (red-team finding). Now: 415 for
    an answer that is not JSON; refused unread, whatever the token, 411 for a chunked body without a length,
    413 and 400 by the declared length."""
    from django.core.files.uploadedfile import SimpleUploadedFile
    from django.test import Client

    browser = Client(enforce_csrf_checks=True)
    url = reverse("rater_answer", args=[rater.token, next_trial(rater).pk])
    made_up = "a" * 32
    browser.cookies["csrftoken"] = made_up
    multipart = browser.post(url, {"csrfmiddlewaretoken": made_up, "f": SimpleUploadedFile("x.bin", b"x" * 1000)})
    assert multipart.status_code == 415 and multipart.json()["error"] == "an answer is sent as application/json"
    huge = browser.post(url, {"csrfmiddlewaretoken": made_up, "f": SimpleUploadedFile("x.bin", b"x" * 70000)})
    assert huge.status_code == 413
    body = json.dumps({"key": str(uuid.uuid4()), "played_to_end": True, "score": 2})
    chunked = browser.generic("POST", url, body, content_type="application/json", HTTP_TRANSFER_ENCODING="chunked",
                              CONTENT_LENGTH="")
    assert chunked.status_code == 411 and "Content-Length" in chunked.json()["error"]
    for declared, status in (("99999999", 413), ("-1", 400), ("1e3", 400)):
        assert browser.generic("POST", url, body, content_type="application/json", CONTENT_LENGTH=declared
                               ).status_code == status, declared
    form = browser.post(url, {"csrfmiddlewaretoken": made_up, "score": "2"})   # not JSON: refused by the view
    assert form.status_code == 415 and form.json()["error"] == "an answer is sent as application/json"
    assert not Response.objects.exists()
