"""evalsite/middleware.py: sessions, users and messages step aside on the paths a token opens (a rater's
pages and answers, the stimuli), and stay everywhere else (the study entry's session, staff pages)."""
from django.contrib.auth.models import User
from django.urls import reverse

from evalsite.studies.assignment import next_trial
from evalsite.studies.rater_views import KNOWN_RATERS
from stimuli.views import media_path

from .factories import answer, enter, make_study, to_trials

UNUSED = ("session", "user", "_messages")


def test_a_raters_requests_carry_no_session_user_or_messages(client, small_set, settings, tmp_path):
    study = make_study(small_set, practice=0)
    _, rater = enter(client, study)
    rater = to_trials(client, rater)
    trial = next_trial(rater)
    settings.STIMULI_ROOT = tmp_path
    (tmp_path / media_path(trial.stimulus).name).write_bytes(b"stimulus")
    client.cookies.pop("sessionid", None)   # what the entry stored is not needed from here on
    replies = [client.get(reverse("rater_home", args=[rater.token])),
               answer(client, trial),
               client.get(reverse("stimulus_media", args=[trial.stimulus_id])),
               client.post(reverse("rater_continue", args=[rater.token]))]
    assert [r.status_code for r in replies] == [200, 201, 200, 302]
    for reply in replies:
        assert not [name for name in UNUSED if hasattr(reply.wsgi_request, name)], reply.wsgi_request.path
        assert "sessionid" not in reply.cookies


def test_the_study_entry_keeps_its_session(client, small_set):
    study = make_study(small_set)
    reply, rater = enter(client, study)
    assert hasattr(reply.wsgi_request, "session")
    assert client.session[KNOWN_RATERS] == [rater.token]   # what recognises a resume from this browser


def test_staff_pages_still_know_their_user(client, small_set):
    make_study(small_set)
    User.objects.create_user("staff", password="pw-staff-123", is_staff=True)
    assert client.login(username="staff", password="pw-staff-123")
    reply = client.get(reverse("study_list"))
    assert reply.status_code == 200 and reply.wsgi_request.user.username == "staff"
