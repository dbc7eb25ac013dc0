"""The study link (evalsite.studies.rater_views.study_entry): admission, resume, invites, limits."""
from datetime import timedelta

from django.urls import reverse
from django.utils import timezone

from evalsite.studies.models import Invite, Rater, Trial

from .factories import enter, make_study


def test_link_with_prolific_params_admits_rater_with_whole_trial_list(client, small_set):
    study = make_study(small_set)
    response, rater = enter(client, study, "PID1", STUDY_ID="S1", SESSION_ID="X1")
    assert response.status_code == 302 and response["Location"] == reverse("rater_home", args=[rater.token])
    assert (rater.platform_study_id, rater.platform_session_id, rater.index) == ("S1", "X1", 0)
    # All 34 stimuli + 1 practice + 1 instructed per session + 1 repeat, written at start.
    assert Trial.objects.filter(rater=rater).count() == 34 + 1 + 2 + 1
    assert len(rater.design_hash) == 64


def test_same_person_resumes_and_never_gets_a_second_trial_set(client, small_set):
    study = make_study(small_set)
    _, first = enter(client, study, "PID1")
    trials = list(Trial.objects.filter(rater=first).values_list("pk", flat=True))
    _, again = enter(client, study, "PID1")
    assert again.pk == first.pk
    assert list(Trial.objects.filter(rater=first).values_list("pk", flat=True)) == trials
    assert Rater.objects.filter(study=study).count() == 1
    _, other = enter(client, study, "PID2")
    assert other.index == 1


def test_invite_token_admits_once_and_unknown_invite_is_refused(client, small_set):
    study = make_study(small_set)
    invite = Invite.objects.create(study=study)
    url = reverse("study_entry", args=[study.code])
    first = client.get(url, {"invite": invite.token})
    second = client.get(url, {"invite": invite.token})
    assert first["Location"] == second["Location"]
    assert Rater.objects.get(study=study).external_id == f"invite:{invite.token}"
    assert client.get(url, {"invite": "nope"}).status_code == 400


def test_link_needs_an_id_unless_open(client, small_set):
    closed = make_study(small_set)
    response = client.get(reverse("study_entry", args=[closed.code]))
    assert response.status_code == 400 and b"PROLIFIC_PID" in response.content
    opened = make_study(small_set, slug="open", open_entry=True)
    first = client.get(reverse("study_entry", args=[opened.code]))
    again = client.get(reverse("study_entry", args=[opened.code]))
    assert first.status_code == 302 and first["Location"] == again["Location"]  # same browser resumes


def test_bad_params_and_unknown_study_answer_4xx(client, small_set):
    study = make_study(small_set)
    assert client.get(reverse("study_entry", args=[study.code]), {"PROLIFIC_PID": "<script>"}).status_code == 400
    assert client.get(reverse("study_entry", args=[study.code]), {"PROLIFIC_PID": "x" * 200}).status_code == 400
    assert client.get(reverse("study_entry", args=["nosuchstudy"])).status_code == 404
    study.active = False
    study.save()
    assert enter(client, study, "P")[0].status_code == 404


def test_rate_limit_per_address(client, small_set, settings, entry_clock):
    settings.VPL_ENTRY_RATE_PER_MINUTE = 3
    study = make_study(small_set)
    codes = [enter(client, study, f"P{i}")[0].status_code for i in range(5)]
    assert codes == [302, 302, 302, 429, 429]
    other = client.get(reverse("study_entry", args=[study.code]), {"PROLIFIC_PID": "Q"}, REMOTE_ADDR="10.0.0.9")
    assert other.status_code == 302


def test_quota_full_then_abandoned_rater_frees_the_slot(client, small_set):
    study = make_study(small_set, quota=1, abandon_minutes=30)
    _, first = enter(client, study, "A")
    refused, nobody = enter(client, study, "B")
    assert refused.status_code == 403 and nobody is None
    Rater.objects.filter(pk=first.pk).update(last_seen=timezone.now() - timedelta(minutes=31))
    admitted, second = enter(client, study, "B")
    assert admitted.status_code == 302 and second.index == 1
    first.refresh_from_db()
    assert first.released
    # The abandoned rater comes back while the slot is taken: refused, trial list kept.
    assert enter(client, study, "A")[0].status_code == 403
    assert Trial.objects.filter(rater=first).exists()


def test_a_released_rater_coming_back_by_its_own_pages_takes_a_free_slot_or_is_refused(client, small_set):
    # It once went on answering after its slot was given away: three raters active on a quota of two.
    import json
    import uuid

    from evalsite.studies.assignment import next_trial
    from evalsite.studies.models import Response

    from .factories import answer, to_trials

    study = make_study(small_set, quota=1, abandon_minutes=30, practice=0)
    _, first = enter(client, study, "A")
    first = to_trials(client, first)
    Rater.objects.filter(pk=first.pk).update(last_seen=timezone.now() - timedelta(minutes=31))
    _, second = enter(client, study, "B")
    first.refresh_from_db()
    assert first.released and second is not None
    trial = next_trial(first)
    refused = answer(client, trial)
    assert refused.status_code == 409 and refused.json()["reason"] == "study_full"
    assert client.get(reverse("rater_home", args=[first.token])).status_code == 403
    assert not Response.objects.filter(trial=trial).exists()
    assert list(Rater.objects.filter(study=study, released=False)) == [second]
    # The slot frees again (B falls silent): A's answer takes it back and is stored, once.
    Rater.objects.filter(pk=second.pk).update(last_seen=timezone.now() - timedelta(minutes=31))
    key = uuid.uuid4()
    stored = answer(client, trial, key)
    assert stored.status_code == 201, stored.content
    assert answer(client, trial, key).status_code == 200
    assert Response.objects.filter(trial=trial).count() == 1
    assert list(Rater.objects.filter(study=study, released=False)) == [first]
    assert json.loads(stored.content)["key"] == str(key)
    assert client.get(reverse("rater_home", args=[first.token])).status_code == 200


def test_quota_subset_assignment_fills_stimuli_evenly(client, small_set):
    study = make_study(small_set, stimuli_per_rater=17, instructed_per_session=0, repeats=0, practice=0)
    for pid in ("A", "B"):
        enter(client, study, pid)
    shown = Trial.objects.filter(rater__study=study).values_list("stimulus_id", flat=True)
    assert len(shown) == 34 and len(set(shown)) == 34  # two raters cover the 34 stimuli once each


def test_a_study_whose_design_cannot_be_built_is_not_open(client, small_set):
    from stimuli.models import Stimulus

    study = make_study(small_set, kind="preference")
    Stimulus.objects.filter(stimulus_set=small_set, condition="separate").update(condition="no_head")
    Stimulus.objects.filter(stimulus_set=small_set, condition="jdbn3").update(condition="jdbn2")
    response, rater = enter(client, study)
    assert response.status_code == 404 and rater is None and b"not open yet" in response.content


def test_rate_limit_behind_a_trusted_proxy_counts_the_forwarded_address(client, small_set, settings, entry_clock):
    settings.VPL_ENTRY_RATE_PER_MINUTE = 1
    settings.VPL_TRUSTED_PROXIES = 1
    study = make_study(small_set)
    url = reverse("study_entry", args=[study.code])

    def hit(pid, forwarded):
        return client.get(url, {"PROLIFIC_PID": pid}, REMOTE_ADDR="127.0.0.1", HTTP_X_FORWARDED_FOR=forwarded).status_code

    assert hit("A", "203.0.113.5") == 302
    assert hit("B", "203.0.113.6") == 302  # another rater behind the same proxy
    assert hit("C", "198.51.100.1, 203.0.113.5") == 429  # a forged left entry does not help
    assert hit("D", "not-an-ip") == 302  # unparseable: the proxy's own address, first hit


def test_rater_pages_are_never_cached(client, small_set):
    study = make_study(small_set)
    response, rater = enter(client, study)
    assert "no-store" in response["Cache-Control"]
    assert "no-store" in client.get(reverse("rater_home", args=[rater.token]))["Cache-Control"]
