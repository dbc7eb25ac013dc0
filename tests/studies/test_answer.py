"""The answer endpoint (rater_answer): stored once, idempotent, refused with clear 4xx errors."""
import re
import uuid
from concurrent.futures import ThreadPoolExecutor

import pytest
import requests
from django.test import Client
from django.urls import reverse

from evalsite.studies.assignment import next_trial
from evalsite.studies.models import Rater, Response

from .factories import answer, enter, make_study, to_trials


@pytest.fixture
def rating_rater(client, small_set):
    study = make_study(small_set, practice=0, instructed_per_session=0, repeats=0)
    _, rater = enter(client, study)
    return to_trials(client, rater)


def test_answer_is_stored_with_its_fields(client, rating_rater):
    trial = next_trial(rating_rater)
    key = uuid.uuid4()
    r = answer(client, trial, key, score=3.14, response_time_ms=987, log=[{"t": 1, "type": "play"}])
    assert r.status_code == 201 and r.json()["ok"]
    stored = Response.objects.get(trial=trial)
    assert (stored.key, stored.score, stored.response_time_ms, stored.log) == (key, 3.14, 987, [{"t": 1, "type": "play"}])
    assert next_trial(rating_rater).index == trial.index + 1


def test_repeated_submit_returns_the_stored_answer_and_stores_nothing_new(client, rating_rater):
    trial = next_trial(rating_rater)
    key = uuid.uuid4()
    assert answer(client, trial, key, score=1.0, response_time_ms=900).status_code == 201
    # a retry after a lost reply: the same answer; its log and timings may differ (a reloaded page)
    again = answer(client, trial, key, score=1.0, response_time_ms=2500, log=[{"t": 1, "type": "play"}])
    assert again.status_code == 200 and again.json()["score"] == 1.0
    assert Response.objects.filter(trial=trial).count() == 1


def test_the_same_key_with_another_answer_is_answered_elsewhere_not_stored(client, rating_rater):
    """A duplicated tab copies sessionStorage, and with it the trial's key: its different answer was told
    200 ("stored") while the first one was kept (red-team finding). It is a 409 the page shows as answered
    elsewhere; a malformed payload under the key is a 400 as any other."""
    trial = next_trial(rating_rater)
    key = uuid.uuid4()
    assert answer(client, trial, key, score=1.0).status_code == 201
    other = answer(client, trial, key, score=4.0)
    assert other.status_code == 409 and other.json()["reason"] == "answered_elsewhere"
    assert "another answer" in other.json()["error"]
    assert answer(client, trial, key, score="x").status_code == 400
    assert answer(client, trial, key, playback_failed=True, log=[{"t": 1, "type": "error"}]).status_code == 409
    assert answer(client, trial, str(key).upper(), score=1.0).status_code == 200
    assert list(Response.objects.filter(trial=trial).values_list("score", flat=True)) == [1.0]


def test_a_retry_is_recognised_however_its_uuid_key_is_spelled(client, rating_rater):
    # The key is parsed as a UUID, so upper case, braces, urn:uuid: and bare hex are one key: a retry in
    # another spelling is the same answer (200), not "answered in another tab" (409).
    trial = next_trial(rating_rater)
    key = uuid.uuid4()
    assert answer(client, trial, str(key).upper(), score=1.0).status_code == 201
    for spelling in (str(key).upper(), str(key), "{%s}" % key, key.urn, key.hex):
        again = answer(client, trial, spelling, score=1.0)
        assert again.status_code == 200 and again.json()["key"] == str(key), spelling
    assert answer(client, trial, uuid.uuid4(), score=4.0).status_code == 409
    assert Response.objects.filter(trial=trial).count() == 1


def test_already_answered_trial_with_another_key_is_409(client, rating_rater):
    trial = next_trial(rating_rater)
    answer(client, trial, score=1.0)
    r = answer(client, trial, score=2.0)
    assert r.status_code == 409 and "already answered" in r.json()["error"]
    assert Response.objects.get(trial=trial).score == 1.0


@pytest.mark.parametrize("body, field", [
    ({"score": 5.01}, "score"), ({"score": -0.1}, "score"), ({"score": "3"}, "score"), ({"score": None}, "score"),
    ({"score": True}, "score"), ({"score": 2.123456789}, "score"), ({"score": 3.14159}, "score"),
    ({"key": "not-a-uuid"}, "key"), ({"played_to_end": False}, "played_to_end"),
    ({"response_time_ms": -5}, "response_time_ms"), ({"response_time_ms": 1.9}, "response_time_ms"),
    ({"page_time_ms": 0.5}, "page_time_ms"), ({"log": "x"}, "log"), ({"playback_failed": "yes"}, "playback_failed"),
])
def test_bad_values_are_400_naming_the_field(client, rating_rater, body, field):
    trial = next_trial(rating_rater)
    r = answer(client, trial, **body)
    assert r.status_code == 400 and r.json()["error"].startswith(field)
    assert not Response.objects.filter(trial=trial).exists()


def test_rater_cannot_answer_another_raters_trial(client, small_set):
    study = make_study(small_set, practice=0)
    _, a = enter(client, study, "A")
    _, b = enter(client, study, "B")
    a, b = to_trials(client, a), to_trials(client, b)
    b_trial = next_trial(b)
    url = reverse("rater_answer", args=[a.token, b_trial.pk])
    r = client.post(url, {"key": str(uuid.uuid4()), "score": 1, "played_to_end": True}, content_type="application/json")
    assert r.status_code == 404
    assert not Response.objects.filter(trial=b_trial).exists()


def test_trials_must_be_answered_in_order_and_only_while_doing_trials(client, small_set):
    study = make_study(small_set, practice=0)
    _, rater = enter(client, study)
    first = rater.trials.order_by("index").first()
    assert answer(client, first).status_code == 409  # still on the consent page
    rater = to_trials(client, rater)
    later = rater.trials.order_by("index")[3]
    assert answer(client, later).status_code == 409
    session_two = rater.trials.filter(session=2).first()
    assert answer(client, session_two).status_code == 409


def test_playback_failure_is_recorded_and_moves_on(client, rating_rater):
    trial = next_trial(rating_rater)
    r = answer(client, trial, score=None, played_to_end=False, playback_failed=True,
               log=[{"t": 5, "type": "play", "video": "main"}, {"t": 90, "type": "error", "video": "main", "code": 4}])
    assert r.status_code == 201
    stored = Response.objects.get(trial=trial)
    assert stored.playback_failed and stored.score is None
    assert next_trial(rating_rater).pk != trial.pk


def test_preference_sides_and_optional_no_preference(client, small_set):
    for allow, expected in ((False, 400), (True, 201)):
        study = make_study(small_set, kind="preference", slug=f"pref-{allow}", practice=0, allow_no_preference=allow)
        _, rater = enter(client, study, f"P{allow}")
        rater = to_trials(client, rater)
        assert answer(client, next_trial(rater), side="none").status_code == expected
    assert answer(client, next_trial(rater), side="middle").status_code == 400


def test_post_without_csrf_token_is_refused(small_set):
    browser = Client(enforce_csrf_checks=True)
    study = make_study(small_set, practice=0)
    _, rater = enter(browser, study)
    consent = browser.post(reverse("rater_consent", args=[rater.token]), {"agree": "yes"})
    assert consent.status_code == 403
    trial = rater.trials.order_by("index").first()
    r = browser.post(reverse("rater_answer", args=[rater.token, trial.pk]), {"key": str(uuid.uuid4())},
                     content_type="application/json")
    assert r.status_code == 403


@pytest.mark.django_db(transaction=True)
def test_concurrent_submissions_over_http_store_exactly_one_answer(live_server, small_set):
    study = make_study(small_set, practice=0, instructed_per_session=0, repeats=0)
    session = requests.Session()
    page = session.get(f"{live_server.url}{reverse('study_entry', args=[study.code])}?PROLIFIC_PID=C1").text
    token = re.search(r'name="csrfmiddlewaretoken" value="([^"]+)"', page).group(1)
    rater = study.raters.get()
    for step in ("rater_consent", "rater_start"):
        session.post(live_server.url + reverse(step, args=[rater.token]), {"csrfmiddlewaretoken": token, "agree": "yes"})
    trials = list(rater.trials.order_by("index")[:2])

    def post(trial, key, score):
        url = live_server.url + reverse("rater_answer", args=[rater.token, trial.pk])
        body = {"key": key, "score": score, "played_to_end": True}
        return session.post(url, json=body, headers={"X-CSRFToken": session.cookies["csrftoken"]}).status_code

    same_key = str(uuid.uuid4())
    with ThreadPoolExecutor(8) as pool:
        codes = list(pool.map(lambda i: post(trials[0], same_key, 1.0), range(8)))
    assert sorted(codes) == [200] * 7 + [201]
    with ThreadPoolExecutor(8) as pool:
        codes = list(pool.map(lambda i: post(trials[1], str(uuid.uuid4()), i / 2), range(8)))
    assert sorted(codes) == [201] + [409] * 7
    assert Response.objects.filter(trial__in=trials).count() == 2
    assert Response.objects.get(trial=trials[0]).key == uuid.UUID(same_key)


def test_a_submit_is_three_statements_two_on_postgresql_and_locks_the_rater_row_only(
        client, rating_rater, django_assert_num_queries):
    """Lock and read the rater with the answered trial (and its stimuli's durations) and its trial list,
    then insert the answer and update the rater: one statement on PostgreSQL (plus the savepoints of the
    transaction; on PostgreSQL the lock names the rater's table, not the study or the trial it joins)."""
    from django.db import connection

    trial = next_trial(rating_rater)
    postgres = connection.vendor == "postgresql"
    with django_assert_num_queries(4 if postgres else 5) as captured:
        assert answer(client, trial, score=2.0).status_code == 201
    sql = [q["sql"] for q in captured.captured_queries]
    kinds = [s.split()[0] for s in sql if not s.startswith(("SAVEPOINT", "RELEASE SAVEPOINT"))]
    assert kinds == (["SELECT", "WITH"] if postgres else ["SELECT", "INSERT", "UPDATE"])
    rater = Rater.objects.get(pk=rating_rater.pk)
    assert Response.objects.get(trial=trial).score == 2.0 and rater.last_seen > rating_rater.last_seen
    others = trial.rater.trials.exclude(pk=trial.pk).values_list("pk", flat=True)
    # the first read names the rater and the answered trial only
    assert trial.rater.token in sql[1] and trial.pk in sql[1] and not any(pk in sql[1] for pk in others), sql[1]
    if connection.vendor == "postgresql":
        # the lock names the rater table's alias only (evalsite/studies/plain_sql.py), not the study's
        assert re.search(r'FROM "studies_rater" r INNER JOIN "studies_study" s ON .* FOR UPDATE OF r$', sql[1]), sql[1]


@pytest.mark.django_db(transaction=True)
def test_a_submit_that_waited_for_the_lock_sees_the_answer_committed_meanwhile(client, small_set):
    """The next trial's submit, sent while the previous answer's transaction holds the rater's lock, is
    stored once that commits (201), not refused as out of order: the trial list it read with its lock is
    read again when the locked row is newer than its statement's snapshot (assignment.rater_with_trial).
    On PostgreSQL the snapshot is taken before the lock is awaited; SQLite's BEGIN IMMEDIATE waits first."""
    import threading

    from django.db import connection, connections

    from evalsite.studies import answers

    study = make_study(small_set, practice=0, instructed_per_session=0, repeats=0)
    _, rater = enter(client, study)
    rater = to_trials(client, rater)
    first, second = rater.trials.order_by("index")[:2]
    written, go, results = threading.Event(), threading.Event(), {}
    real = answers.insert_and_update

    def held(new, existing, names):   # the first answer's transaction waits after its writes
        out = real(new, existing, names)
        if threading.current_thread().name == "first":
            written.set()
            assert go.wait(30)
        return out

    def run(name, trial):
        try:
            results[name] = answers.submit(rater.token, trial.pk, {"key": str(uuid.uuid4()), "score": 2.0,
                                                                    "played_to_end": True, "response_time_ms": 900})
        except answers.AnswerError as error:
            results[name] = (error.status, str(error))
        finally:
            connections.close_all()

    answers.insert_and_update = held
    try:
        a = threading.Thread(target=run, args=("first", first), name="first")
        a.start()
        assert written.wait(30)
        b = threading.Thread(target=run, args=("second", second), name="second")
        b.start()
        if connection.vendor == "postgresql":   # until the second submit waits for the rater's row lock
            for _ in range(300):
                with connection.cursor() as cursor:
                    cursor.execute("SELECT count(*) FROM pg_locks WHERE NOT granted")
                    if cursor.fetchone()[0]:
                        break
                threading.Event().wait(0.05)
            else:
                raise AssertionError("the second submit never waited for the lock")
        else:
            threading.Event().wait(0.5)
        go.set()
        a.join(30)
        b.join(30)
    finally:
        answers.insert_and_update = real
        go.set()
    assert results["first"][0] == 201 and results["second"][0] == 201, results
    assert Response.objects.filter(trial__in=[first, second]).count() == 2
