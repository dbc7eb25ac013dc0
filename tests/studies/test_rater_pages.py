"""The rater's pages (rater_home, consent, start, continue): the flow from consent to completion code."""
import uuid
from datetime import timedelta

from django.urls import reverse
from django.utils import timezone

from evalsite.studies.assignment import next_trial
from evalsite.studies.models import BREAK, DONE, TRIALS, Rater, Response, Trial

from .factories import answer, enter, make_study, to_trials


def home(client, rater):
    return client.get(reverse("rater_home", args=[rater.token])).content.decode()


def test_consent_then_instructions_then_practice_trial(client, small_set):
    study = make_study(small_set)
    _, rater = enter(client, study)
    assert "Consent to take part" in home(client, rater)
    refused = client.post(reverse("rater_consent", args=[rater.token]), {})
    assert refused.status_code == 400
    client.post(reverse("rater_consent", args=[rater.token]), {"agree": "yes"})
    assert "Instructions" in home(client, rater)
    client.post(reverse("rater_start", args=[rater.token]))
    page = home(client, rater)
    trial = next_trial(Rater.objects.get(pk=rater.pk))
    assert trial.session == 0 and "Practice" in page
    assert reverse("stimulus_media", args=[trial.stimulus_id]) in page
    assert 'id="score" class="untouched"' in page and "less natural" in page and "more natural" in page


def test_sessions_break_minimum_wait_and_completion(client, small_set):
    study = make_study(small_set, min_break_minutes=10, practice=1)
    _, rater = enter(client, study)
    rater = to_trials(client, rater)
    while (trial := next_trial(rater)) is not None:
        assert answer(client, trial, score=5.0 if trial.instructed_score == 5.0 else 0.0).status_code == 201
        rater.refresh_from_db()
    assert rater.state == BREAK and rater.session == 1
    page = home(client, rater)
    assert "Time for a break" in page and "opens in about 10 minutes" in page
    client.post(reverse("rater_continue", args=[rater.token]))
    rater.refresh_from_db()
    assert rater.state == BREAK  # too early: still on the break
    Rater.objects.filter(pk=rater.pk).update(break_started_at=timezone.now() - timedelta(minutes=11))
    assert 'id="continue"' in home(client, rater)
    client.post(reverse("rater_continue", args=[rater.token]))
    rater.refresh_from_db()
    assert (rater.state, rater.session) == (TRIALS, 2)
    assert "Part 2" in home(client, rater)
    while (trial := next_trial(rater)) is not None:
        answer(client, trial, score=5.0 if trial.instructed_score == 5.0 else 0.0)
        rater.refresh_from_db()
    assert rater.state == DONE
    assert study.completion_code in home(client, rater)


def test_progress_bar_counts_answered_trials(client, small_set):
    study = make_study(small_set, practice=0)
    _, rater = enter(client, study)
    rater = to_trials(client, rater)
    total = rater.trials.count()
    answer(client, next_trial(rater), score=5.0 if next_trial(rater).instructed_score == 5.0 else 0.0)
    assert f"1 of {total} done" in home(client, rater)


def test_too_many_failed_checks_end_the_study(client, small_set):
    study = make_study(small_set, practice=0, instructed_per_session=3, end_on_attention_failures=2)
    _, rater = enter(client, study)
    rater = to_trials(client, rater)
    while (trial := next_trial(rater)) is not None and rater.state == TRIALS:
        wrong = {0.0: 5.0, 5.0: 0.0}.get(trial.instructed_score, 2.5)
        answer(client, trial, score=wrong)
        rater.refresh_from_db()
    assert rater.state == "ended"
    assert rater.trials.filter(response__attention_passed=False).count() == 2
    assert "The study has ended" in home(client, rater)


def test_unknown_rater_token_is_404(client, db):
    assert client.get(reverse("rater_home", args=["nope"])).status_code == 404
    assert client.post(reverse("rater_start", args=["nope"])).status_code == 404


def test_trial_page_prefetches_the_next_trials_video(client, small_set):
    study = make_study(small_set, practice=0)
    _, rater = enter(client, study)
    rater = to_trials(client, rater)
    first, second = rater.trials.order_by("index")[:2]
    page = home(client, rater)
    assert f'<link rel="prefetch" href="{reverse("stimulus_media", args=[second.stimulus_id])}"' in page


def _tampered(token):
    """The token with its last character changed (to "0", or "1" where it was "0": a token ending in "0"
    came back unchanged, and was accepted, in one run of 62)."""
    return token[:-1] + ("1" if token.endswith("0") else "0")


def test_a_trial_page_gives_a_form_token_for_the_cookie_and_leaves_the_cookie_alone(small_set):
    """The trial page's token (vpl/csrf_token.py) is one Django's CSRF check takes for the browser's cookie;
    the cookie is set where the browser has none and not sent again where it has one."""
    import json
    import re
    import uuid

    from django.test import Client

    client = Client(enforce_csrf_checks=True)
    study = make_study(small_set, practice=0, instructed_per_session=0, repeats=0)
    _, rater = enter(client, study)
    form = client.get(reverse("rater_home", args=[rater.token])).content.decode()   # the consent form
    secret = client.cookies["csrftoken"].value
    token = re.search(r'name="csrfmiddlewaretoken" value="([^"]+)"', form).group(1)
    client.post(reverse("rater_consent", args=[rater.token]), {"agree": "yes", "csrfmiddlewaretoken": token})
    form = client.get(reverse("rater_home", args=[rater.token])).content.decode()
    token = re.search(r'name="csrfmiddlewaretoken" value="([^"]+)"', form).group(1)
    client.post(reverse("rater_start", args=[rater.token]), {"csrfmiddlewaretoken": token})
    page = client.get(reverse("rater_home", args=[rater.token]))
    assert "trial-data" in page.content.decode() and "csrftoken" not in page.cookies
    token = re.search(r'name="csrfmiddlewaretoken" value="([^"]+)"', page.content.decode()).group(1)
    assert token[32:] != secret
    trial = next_trial(Rater.objects.get(pk=rater.pk))
    url = reverse("rater_answer", args=[rater.token, trial.pk])
    body = json.dumps({"key": str(uuid.uuid4()), "played_to_end": True, "response_time_ms": 1200,
                       **({"score": 2.5} if trial.stimulus_id else {"side": "left"})})
    assert client.post(url, body, content_type="application/json", headers={"X-CSRFToken": _tampered(token)}
                       ).status_code == 403
    assert client.post(url, body, content_type="application/json", headers={"X-CSRFToken": token}).status_code == 201
    fresh = Client(enforce_csrf_checks=True)   # a browser without the cookie gets one with the page
    page = fresh.get(reverse("rater_home", args=[rater.token]))
    assert "csrftoken" in page.cookies and page.cookies["csrftoken"].value != secret


def statements(captured):
    """The SQL statements of a request, without the savepoints the test's transaction adds."""
    return [q["sql"].split()[0] for q in captured.captured_queries
            if not q["sql"].startswith(("SAVEPOINT", "RELEASE SAVEPOINT", "ROLLBACK TO SAVEPOINT"))]


def test_a_trial_page_reads_the_rater_with_its_trial_list_then_two_trials_only(client, small_set, django_assert_num_queries):
    """The rater with its trial list (ids, sessions, answers; one statement), then the columns of the trial
    shown and of the one after it (prefetched) in one read; the first view of a trial also records when it
    was served; a reload reads only."""
    study = make_study(small_set, practice=0, instructed_per_session=0, repeats=0)
    _, rater = enter(client, study)
    rater = to_trials(client, rater)   # the start just recorded last_seen
    with django_assert_num_queries(3) as captured:
        page = home(client, rater)
    assert statements(captured) == ["SELECT", "SELECT", "UPDATE"] and "trial-data" in page
    ids = list(Trial.objects.filter(rater=rater).order_by("index").values_list("pk", flat=True))
    read = captured.captured_queries[1]["sql"]   # with its parameters filled in
    assert [pk in read for pk in ids] == [True, True] + [False] * (len(ids) - 2), read
    with django_assert_num_queries(2) as captured:
        reload = home(client, rater)
    assert statements(captured) == ["SELECT", "SELECT"] and "trial-data" in reload


def test_the_trial_list_read_with_the_rater_is_the_list_read_alone(client, small_set):
    """rater_with_trial_list's JSON column decodes to _trial_list_sql's rows, in index order (SQLite's
    json_group_array has no ORDER BY: the trials are stored here out of index order), answered or not, with
    each answer's attention verdict and playback failure as the database gives them."""
    from django.db import connection

    from evalsite.studies.assignment import _trial_list_sql, rater_with_trial_list

    study = make_study(small_set, practice=0, instructed_per_session=0, repeats=0)
    _, rater = enter(client, study)
    rater = to_trials(client, rater)
    trials = list(Trial.objects.filter(rater=rater).order_by("index"))
    # store the rows in reverse index order: an aggregate that follows storage order would come out reversed
    Trial.objects.filter(rater=rater).delete()
    for t in reversed(trials):
        t.save(force_insert=True)
    Response.objects.create(trial=trials[0], key=uuid.uuid4(), score=1.0, attention_passed=False)
    Response.objects.create(trial=trials[1], key=uuid.uuid4(), score=2.0, attention_passed=True,
                            playback_failed=True)
    with connection.cursor() as cursor:
        cursor.execute(_trial_list_sql(), [rater.pk])
        alone = cursor.fetchall()
    found, listed = rater_with_trial_list(rater.token)
    assert found.pk == rater.pk and len(listed) == len(alone) == len(trials) >= 3
    assert [row[0] for row in listed] == [t.pk for t in trials]
    for mine, theirs in zip(listed, alone):
        assert (mine[0], mine[1], mine[2] is None, mine[3], mine[4]) == \
            (theirs[0], theirs[1], theirs[2] is None, theirs[3], theirs[4])
    assert [bool(row[3]) for row in listed[:2]] == [False, True] and listed[2][2:] == (None, None, None)
    assert [bool(row[4]) for row in listed[:2]] == [False, True]


def test_a_trial_page_records_last_seen_after_thirty_seconds(client, small_set, django_assert_num_queries):
    study = make_study(small_set, practice=0, instructed_per_session=0, repeats=0)
    _, rater = enter(client, study)
    rater = to_trials(client, rater)
    home(client, rater)
    away = timezone.now() - timedelta(seconds=31)
    Rater.objects.filter(pk=rater.pk).update(last_seen=away)
    with django_assert_num_queries(3) as captured:
        home(client, rater)
    assert statements(captured) == ["SELECT", "UPDATE", "SELECT"]
    assert Rater.objects.get(pk=rater.pk).last_seen > away + timedelta(seconds=30)


def test_audio_stimuli_get_an_audio_player_and_video_stimuli_a_video_player(client, small_set):
    from stimuli.models import Stimulus

    for kind in ("rating", "preference"):
        study = make_study(small_set, kind=kind, slug=f"players-{kind}", practice=0)
        _, rater = enter(client, study, f"p-{kind}")
        rater = to_trials(client, rater)
        page = home(client, rater)
        assert page.count('<video class="stimulus"') == (1 if kind == "rating" else 2) and "<audio" not in page
        Stimulus.objects.filter(stimulus_set=small_set).update(media_kind="audio")
        page = home(client, rater)
        trial = next_trial(Rater.objects.get(pk=rater.pk))
        shown = [trial.stimulus_id] if kind == "rating" else [trial.left_id, trial.right_id]
        for sid in shown:
            assert f'<audio class="stimulus" src="{reverse("stimulus_media", args=[sid])}"' in page
        assert "<video" not in page
        Stimulus.objects.filter(stimulus_set=small_set).update(media_kind="video")


def test_acr_cmos_and_mushra_pages_play_audio_stimuli_in_audio_players(client, small_set):
    from stimuli.models import Stimulus

    for i, stimulus in enumerate(Stimulus.objects.filter(stimulus_set=small_set)):
        Stimulus.objects.filter(pk=stimulus.pk).update(checksum=f"{i:064d}", media_kind="audio")
    studies = [
        make_study(small_set, kind="acr", slug="audio-acr", practice=0, instructed_per_session=0),
        make_study(small_set, kind="cmos", slug="audio-cmos", practice=0, instructed_per_session=0),
        make_study(small_set, kind="mushra", slug="audio-mushra", practice=0, instructed_per_session=0, repeats=0,
                   sessions=1, conditions=[{"name": "original", "role": "reference"},
                                           {"name": "no_head", "role": "hidden_reference"}, "jdbn3", "separate"]),
    ]
    for study in studies:
        _, rater = enter(client, study, f"a-{study.kind}")
        rater = to_trials(client, rater)
        page = home(client, rater)
        assert '<audio class="stimulus"' in page and "<video" not in page, study.kind
