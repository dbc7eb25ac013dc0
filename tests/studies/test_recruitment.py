"""Recruitment (evalsite.studies.recruitment): participant ids, completion and screen-out exits, approvals."""
import io
import logging
from datetime import timedelta

import pandas as pd
import pytest
from django.contrib.auth.models import User
from django.core.exceptions import ValidationError
from django.core.management import call_command
from django.urls import reverse
from django.utils import timezone

from evalsite.studies.assignment import next_trial
from evalsite.studies.models import DONE, ENDED, TRIALS, Invite, Rater
from evalsite.studies.recruitment import normalise_participant_id, participant_id

from .factories import answer, make_study, to_trials

PID = "5a9d64f5f6dfdd0001eaa73d"  # the example id in Prolific's documentation
SHORT = dict(stimuli_per_rater=2, practice=0, instructed_per_session=0, repeats=0, sessions=1)


def entry(client, study, pid, **params):
    return client.get(reverse("study_entry", args=[study.code]), {"PROLIFIC_PID": pid, **params})


def home(client, rater):
    return client.get(reverse("rater_home", args=[rater.token])).content.decode()


def finish(client, rater):
    rater = to_trials(client, rater)
    while (trial := next_trial(rater)) is not None and rater.state == TRIALS:
        assert answer(client, trial, score=5.0 if trial.instructed_score == 5.0 else 0.0).status_code == 201
        rater.refresh_from_db()
    return rater


@pytest.mark.parametrize("raw", [
    PID, PID.upper(), f" {PID} ", f"{PID}.", f"{PID},", f"\t{PID}\n", f"{PID[:12]} {PID[12:]}", f"\u201c{PID}\u201d",
    "\uff15a9d64f5f6dfdd0001eaa73d",  # a full-width first digit, as some input methods type it
])
def test_variant_spellings_normalise_to_one_id(raw):
    assert normalise_participant_id(raw) == PID


def test_prolific_id_format_is_checked_only_on_prolific_studies():
    assert participant_id(PID.upper() + ".", "prolific") == (PID, None)
    for bad in ("PID1", PID[:-1], PID + "0", "g" * 24, PID[:23] + "-"):
        value, problem = participant_id(bad, "prolific")
        assert value is None and "24 hexadecimal digits" in problem, bad
    assert participant_id("Lab-07.", "") == ("lab-07", None)
    assert participant_id("<script>", "")[0] is None


def test_one_person_cannot_join_twice_under_variant_spellings(client, small_set):
    study = make_study(small_set, platform="prolific", **SHORT)
    for raw in (PID, PID.upper(), f" {PID}.", f"{PID}\n"):
        assert entry(client, study, raw).status_code == 302
    assert list(Rater.objects.filter(study=study).values_list("external_id", flat=True)) == [f"prolific:{PID}"]
    refused = entry(client, study, "PID1")
    assert refused.status_code == 400 and b"24 hexadecimal digits" in refused.content
    lab = make_study(small_set, slug="lab", **SHORT)
    for raw in ("Anna-1", "anna-1 ", "ANNA-1!"):
        entry(client, lab, raw)
    assert Rater.objects.filter(study=lab).count() == 1


def test_returning_rater_keeps_the_first_platform_ids_and_a_mismatch_is_logged(client, small_set, caplog):
    study = make_study(small_set, platform="prolific", **SHORT)
    entry(client, study, PID, STUDY_ID="study-a")
    rater = Rater.objects.get(study=study)
    assert (rater.platform_study_id, rater.platform_session_id) == ("study-a", "")
    entry(client, study, PID, STUDY_ID="study-a", SESSION_ID="sess-1")  # first SESSION_ID: kept
    with caplog.at_level(logging.WARNING, logger="evalsite.studies.recruitment"):
        entry(client, study, PID, STUDY_ID="study-b", SESSION_ID="sess-2")
    rater.refresh_from_db()
    assert (rater.platform_study_id, rater.platform_session_id) == ("study-a", "sess-1")
    messages = [r.getMessage() for r in caplog.records]
    assert any("platform_study_id 'study-b'" in m and "'study-a'" in m for m in messages)
    assert any("platform_session_id 'sess-2'" in m and "'sess-1'" in m for m in messages)
    assert Rater.objects.filter(study=study).count() == 1


def test_completed_prolific_rater_is_sent_to_the_completion_url_with_the_code(client, small_set):
    study = make_study(small_set, platform="prolific", screenout_code="CSCREEN1", **SHORT)
    study.completion_code = "C1A2B3C4"
    study.save()
    entry(client, study, PID)
    rater = finish(client, Rater.objects.get(study=study))
    assert rater.state == DONE
    page = home(client, rater)
    url = "https://app.prolific.com/submissions/complete?cc=C1A2B3C4"
    assert f'<meta http-equiv="refresh" content="5;url={url}">' in page
    assert 'id="completion-code">C1A2B3C4<' in page and f'href="{url}"' in page
    assert "CSCREEN1" not in page


def test_rater_ended_by_checks_gets_the_screenout_code_never_the_completion_code(client, small_set):
    study = make_study(small_set, platform="prolific", screenout_code="CSCREEN1", practice=0, sessions=1,
                       stimuli_per_rater=2, instructed_per_session=2, repeats=0, end_on_attention_failures=1)
    study.completion_code = "C1A2B3C4"
    study.save()
    entry(client, study, PID)
    rater = to_trials(client, Rater.objects.get(study=study))
    while (trial := next_trial(rater)) is not None and rater.state == TRIALS:
        answer(client, trial, score={0.0: 5.0, 5.0: 0.0}.get(trial.instructed_score, 2.5))
        rater.refresh_from_db()
    assert rater.state == ENDED
    page = home(client, rater)
    assert "C1A2B3C4" not in page
    screen = "https://app.prolific.com/submissions/complete?cc=CSCREEN1"
    assert f'content="5;url={screen}"' in page and 'id="screenout-code">CSCREEN1<' in page


def test_ended_rater_without_a_screenout_code_gets_no_code_and_no_redirect(client, small_set):
    study = make_study(small_set, platform="prolific", **SHORT)
    entry(client, study, PID)
    rater = Rater.objects.get(study=study)
    Rater.objects.filter(pk=rater.pk).update(state=ENDED)
    page = home(client, rater)
    assert study.completion_code not in page and "refresh" not in page and "submissions/complete" not in page


def test_invited_rater_sees_the_link_but_is_not_redirected(client, small_set):
    study = make_study(small_set, completion_url="https://example.org/done", **SHORT)
    invite = Invite.objects.create(study=study)
    client.get(reverse("study_entry", args=[study.code]), {"invite": invite.token})
    rater = finish(client, Rater.objects.get(study=study))
    page = home(client, rater)
    assert 'href="https://example.org/done"' in page and "refresh" not in page


@pytest.mark.parametrize("config, field", [
    ({"screenout_code": "SAME"}, "screenout_code: must differ from the completion code"),
    ({"screenout_code": "bad code!"}, "screenout_code: 1-64"),
    ({"platform": "mturk"}, "platform: must be one of"),
    ({"screenout_url": "javascript:alert(1)"}, "screenout_url: must be an http(s) URL"),
    ({"screenout_url": "https://x.org/?cc=SAME"}, "screenout_url: must not carry the completion code"),
    ({"completion_url": "https://x.org/a", "screenout_url": "https://x.org/a"}, "must differ from completion_url"),
])
def test_exits_that_could_mix_up_complete_and_screened_out_are_refused(small_set, config, field):
    study = make_study(small_set, **config)
    study.completion_code = "SAME"
    with pytest.raises(ValidationError, match=field.replace("(", r"\(").replace(")", r"\)")):
        study.full_clean()


def test_approvals_list_every_rater_with_status_and_code(client, small_set, capsys):
    study = make_study(small_set, platform="prolific", screenout_code="CSCREEN1", abandon_minutes=30, **SHORT)
    study.completion_code = "C1A2B3C4"
    study.save()
    pids = [f"{i:024x}" for i in range(1, 5)]
    for i, pid in enumerate(pids):
        entry(client, study, pid, STUDY_ID="st", SESSION_ID=f"se{i}")
    done, ended, gone, busy = (Rater.objects.get(study=study, index=i) for i in range(4))
    finish(client, done)
    Rater.objects.filter(pk=ended.pk).update(state=ENDED)
    Rater.objects.filter(pk=gone.pk).update(last_seen=timezone.now() - timedelta(minutes=31))
    to_trials(client, busy)
    capsys.readouterr()
    call_command("export_study", study.slug, "--approvals")
    text = capsys.readouterr().out
    frame = pd.read_csv(io.StringIO(text), dtype=str, keep_default_na=False)
    assert list(frame["participant_id"]) == pids
    assert list(frame["status"]) == ["completed", "screened_out", "abandoned", "in_progress"]
    assert list(frame["code"]) == ["C1A2B3C4", "CSCREEN1", "", ""]
    assert list(frame["action"]) == ["approve", "screen out", "none", "wait"]
    assert list(frame["session_id"]) == ["se0", "se1", "se2", "se3"]
    assert list(frame["answered"]) == ["2", "0", "0", "0"] and set(frame["total"]) == {"2"}
    # The same table from the staff page; anonymous visitors are sent to log in.
    url = reverse("study_approvals", args=[study.slug])
    assert client.get(url).status_code == 302
    User.objects.create_user("staff", password="pw-staff-123", is_staff=True)
    client.login(username="staff", password="pw-staff-123")
    response = client.get(url)
    assert response["Content-Type"] == "text/csv; charset=utf-8" and response.content.decode() == text
