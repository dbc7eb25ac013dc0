"""The rater-facing surface under bad ids, values and parameters: always a 4xx, never a 500."""
import json
import uuid
from urllib.parse import quote

import numpy as np
import pytest
from django.test import Client
from django.urls import reverse

from evalsite.studies.assignment import next_trial
from evalsite.studies.models import Response

from .factories import enter, make_study, to_trials

WEIRD = ["", "x" * 300, "\x00", "%00", "../../etc/passwd", "<script>", "' OR 1=1 --", "é🙂", "a/b", " ", "-1", "1e309"]


def strings(rng, n):
    out = list(WEIRD)
    for _ in range(n):
        out.append("".join(chr(int(c)) for c in rng.integers(1, 0x2FF, int(rng.integers(1, 40)))))
    return out


@pytest.fixture
def rater(client, small_set):
    study = make_study(small_set, practice=0)
    _, rater = enter(client, study)
    return to_trials(client, rater)


def test_bad_ids_and_params_answer_4xx(client, rater):
    rng = np.random.default_rng(0)
    study_code, token, trial = rater.study.code, rater.token, next_trial(rater).pk
    for s in strings(rng, 8):
        for params in ({"PROLIFIC_PID": s}, {"invite": s}, {"STUDY_ID": s, "PROLIFIC_PID": "ok"}, {s: s}):
            code = client.get(reverse("study_entry", args=[study_code]), params).status_code
            assert code in (302, 400, 429), (params, code)
        quoted = quote(s, safe="") or "x"
        for path in (f"/s/{quoted}/", f"/r/{quoted}/", f"/r/{token}/t/{quoted}/answer", f"/r/{quoted}/t/{trial}/answer"):
            for method in (client.get, client.post):
                code = method(path).status_code
                assert 400 <= code < 500, (method.__name__, path, code)
    for action in ("rater_consent", "rater_start", "rater_continue", "rater_answer"):
        args = [token, trial] if action == "rater_answer" else [token]
        assert client.get(reverse(action, args=args)).status_code == 405


def test_bad_answer_bodies_answer_4xx_and_store_nothing(client, rater):
    rng = np.random.default_rng(1)
    trial = next_trial(rater)
    url = reverse("rater_answer", args=[rater.token, trial.pk])
    key = str(uuid.uuid4())
    bodies = [b"", b"{", b"[]", b"null", b"42", b'"x"', b"NaN", b'{"key": NaN}', b"\xff\xfe", b'{"score": Infinity}']
    values = [None, True, -1, 5.0001, 1e308, "2", [], {}, "\x00", -0.0001, float("-inf")]
    payloads = [{"key": key, "played_to_end": True, "score": v} for v in values]
    payloads += [{"key": v, "played_to_end": True, "score": 2} for v in values]
    payloads += [{"key": key, "played_to_end": True, "score": 2, "log": v} for v in ["x", {}, [{"m": "\x00"}], [{}] * 501]]
    payloads += [{"key": key, "played_to_end": True, "score": 2, "response_time_ms": v} for v in values[1:]]
    payloads += [{"key": key, "played_to_end": v, "score": 2} for v in values]
    payloads += [{"key": key, "played_to_end": True, "side": "left"}]
    for _ in range(20):
        payloads.append({k: values[int(rng.integers(len(values)))] for k in ("key", "played_to_end", "score", "playback_failed")})
    for body in bodies + [json.dumps(p, allow_nan=True).encode() for p in payloads]:
        r = client.post(url, body, content_type="application/json")
        # (Django's test client sends no Content-Type with an empty body: not JSON, 415)
        assert r.status_code in ((415,) if body == b"" else (400, 201)), (body[:80], r.status_code)
        if r.status_code == 201:  # a random payload that happened to be a valid playback failure
            Response.objects.filter(trial=trial).delete()
            rater.refresh_from_db()
    assert not Response.objects.filter(trial=trial, playback_failed=False).exists()


def test_lone_surrogates_in_the_log_are_refused_naming_the_event(client, rater):
    # JSON can spell half a UTF-16 pair ("\\ud800"); PostgreSQL's jsonb refuses it, so it once gave a 500.
    trial = next_trial(rater)
    url = reverse("rater_answer", args=[rater.token, trial.pk])
    for log in ([{"type": "play", "video": "\ud800", "t": 0}], [{"\udfff": 1}], [{}, {"m": "ok \udbff"}]):
        r = client.post(url, json.dumps({"key": str(uuid.uuid4()), "played_to_end": True, "score": 2, "log": log}),
                        content_type="application/json")
        assert r.status_code == 400 and "lone surrogates" in r.json()["error"], (log, r.content)
        assert r.json()["error"].startswith(f"log[{len(log) - 1}].")
    assert not Response.objects.filter(trial=trial).exists()


def test_csrf_failure_and_errors_show_no_stack_trace(small_set, settings):
    settings.DEBUG = False
    browser = Client(enforce_csrf_checks=True)
    study = make_study(small_set)
    _, rater = enter(browser, study)
    r = browser.post(reverse("rater_consent", args=[rater.token]), {"agree": "yes"})
    assert r.status_code == 403 and b"Traceback" not in r.content


def _raw_answer(client, rater, body):
    url = reverse("rater_answer", args=[rater.token, next_trial(rater).pk])
    return client.post(url, body, content_type="application/json")


def test_a_400_digit_score_is_400_not_an_overflow(client, rater):
    body = b'{"key": "%s", "played_to_end": true, "score": %s}' % (str(uuid.uuid4()).encode(), b"9" * 400)
    r = _raw_answer(client, rater, body)
    assert r.status_code == 400 and r.json()["error"].startswith("score")
    body = body.replace(b"9" * 400, b"0." + b"0" * 398 + b"1")  # parses to a tiny float: a valid score
    assert _raw_answer(client, rater, body).status_code == 201


def test_nesting_50000_deep_in_the_body_or_the_log_is_4xx(client, rater, settings):
    deep = b"[" * 50000 + b"]" * 50000
    key = str(uuid.uuid4()).encode()
    in_log = b'{"key": "%s", "played_to_end": true, "score": 2, "log": %s}' % (key, deep)
    assert _raw_answer(client, rater, deep).status_code == 413  # over the body limit: never parsed
    assert _raw_answer(client, rater, in_log).status_code == 413
    settings.VPL_RATER_MAX_BODY_BYTES = 10 ** 6  # let the parser see it: RecursionError must become 400
    assert _raw_answer(client, rater, deep).status_code == 400
    assert _raw_answer(client, rater, in_log).status_code == 400
    shallow = b'{"key": "%s", "played_to_end": true, "score": 2, "log": [{"t": [[[1]]]}]}' % key
    r = _raw_answer(client, rater, shallow)  # parses, but a log event holds only flat scalars
    assert r.status_code == 400 and r.json()["error"].startswith("log[0].t")
    assert not Response.objects.filter(trial__rater=rater).exists()


def test_a_range_header_with_5000_digits_is_not_a_500(client, media_set, settings):
    from stimuli.models import Stimulus

    stimulus = Stimulus.objects.filter(stimulus_set=media_set).first()
    size = (settings.STIMULI_ROOT / stimulus.file_name).stat().st_size
    url = reverse("stimulus_media", args=[stimulus.pk])
    for header in ("bytes=" + "9" * 5000 + "-", "bytes=0-" + "9" * 5000, "bytes=-" + "9" * 5000):
        r = client.get(url, HTTP_RANGE=header)
        assert r.status_code == 200 and int(r["Content-Length"]) == size, header


def test_400_digit_numbers_in_every_kind_and_questionnaire_are_4xx(client, small_set):
    """The OverflowError class wherever a rater sends a number: MUSHRA scores, questionnaire numbers."""
    from stimuli.models import Stimulus

    from .factories import enter as enter_as

    for i, stimulus in enumerate(Stimulus.objects.filter(stimulus_set=small_set)):
        Stimulus.objects.filter(pk=stimulus.pk).update(checksum=f"{i:064d}")  # a hidden reference must differ
    mushra = make_study(small_set, kind="mushra", slug="fuzz-mushra", practice=0, instructed_per_session=0,
                        repeats=0, sessions=1, conditions=[
                            {"name": "original", "role": "reference"}, {"name": "no_head", "role": "hidden_reference"},
                            "jdbn3", "separate"])
    _, rater = enter_as(client, mushra, "mu1")
    rater = to_trials(client, rater)
    trial = next_trial(rater)
    scores = ",".join('{"stimulus": "%s", "score": %s, "played": true}' % (s, "9" * 400 if i == 0 else "50")
                      for i, s in enumerate(trial.stimuli))
    body = '{"key": "%s", "played_to_end": true, "scores": [%s]}' % (uuid.uuid4(), scores)
    r = client.post(reverse("rater_answer", args=[rater.token, trial.pk]), body.encode(), content_type="application/json")
    assert r.status_code == 400 and r.json()["error"].startswith("scores[0]")

    items = {"pre": [{"id": "n", "type": "number", "text": "How many?", "integer": True},
                     {"id": "x", "type": "number", "text": "How much?"}]}
    asking = make_study(small_set, slug="fuzz-questions", questionnaires=items, practice=0, sessions=1)
    _, rater = enter_as(client, asking, "q1")
    client.post(reverse("rater_consent", args=[rater.token]), {"agree": "yes"})
    for data in ({"n": "9" * 400, "x": "1"}, {"n": "1", "x": "9" * 400}, {"n": "9" * 5000, "x": "1"},
                 {"n": "1", "x": "1e999"}):
        r = client.post(reverse("rater_questionnaire", args=[rater.token]), data)
        assert r.status_code == 400, data
