"""Questionnaires (evalsite.studies.questionnaires and questionnaire_views): items, pages, screening, export."""
import math

import pytest
from django.core.exceptions import ValidationError
from django.urls import reverse

from evalsite.studies.assignment import next_trial
from evalsite.studies.export import QUESTIONNAIRE_COLUMNS, questionnaire_frame
from evalsite.studies.models import DONE, ENDED, INSTRUCTIONS, POST_QUESTIONS, PRE_QUESTIONS, TRIALS, QuestionnaireAnswer
from evalsite.studies.questionnaires import check_questionnaires

from .factories import answer, enter, make_study

SHORT = dict(stimuli_per_rater=2, practice=0, instructed_per_session=0, repeats=0, sessions=1)
LIKERT = {"id": "headphones_quality", "type": "likert", "text": {"en": "My headphones are good.",
                                                               "de": "Meine Kopfh\u00f6rer sind gut."}}
POST = [
    {"id": "hours", "type": "number", "text": "How many hours a day do you listen to speech?", "min": 0, "max": 24},
    {"id": "comments", "type": "text", "text": "Any comments?", "required": False},
    {"id": "effort", "type": "likert", "text": "It was hard.", "points": 3, "labels": ["no", "a bit", "very"]},
]
QUESTIONS = {"pre": [{"block": "demographics"}, LIKERT], "post": POST}
PRE_ANSWERS = {"age_band": "25-34", "gender": "female", "native_language": " German ", "hearing": "no",
               "vision": "yes", "device": ["headphones", "desktop"], "headphones_quality": "4"}


def home(client, rater):
    return client.get(reverse("rater_home", args=[rater.token]))


def post(client, rater, data):
    return client.post(reverse("rater_questionnaire", args=[rater.token]), data)


def consent(client, rater):
    client.post(reverse("rater_consent", args=[rater.token]), {"agree": "yes"})
    rater.refresh_from_db()
    return rater


@pytest.mark.parametrize("value, message", [
    ({"pre": [{"id": "a", "type": "single", "text": "Q"}]}, "questionnaires.pre[0].options: a list of at least two"),
    ({"pre": [{"id": "a", "type": "scale", "text": "Q"}]}, "questionnaires.pre[0].type: must be one of"),
    ({"post": [{"id": "A b", "type": "text", "text": "Q"}]}, "questionnaires.post[0].id"),
    ({"post": [{"id": "a", "type": "text", "text": ""}]}, "questionnaires.post[0].text"),
    ({"post": [{"id": "a", "type": "text", "text": "Q"}, {"id": "a", "type": "text", "text": "R"}]},
     "questionnaires.post[1].id: 'a' is used twice"),
    ({"pre": [{"id": "a", "type": "likert", "text": "Q", "points": 7}]}, "questionnaires.pre[0].labels: give 7"),
    ({"pre": [{"id": "a", "type": "number", "text": "Q", "min": 5, "max": 1}]}, "questionnaires.pre[0].min"),
    ({"pre": [{"id": "a", "type": "single", "text": "Q", "options": ["x", "y"], "screen_out": ["z"]}]},
     "questionnaires.pre[0].screen_out"),
    ({"pre": [{"block": "hobbies"}]}, "questionnaires.pre[0].block: must be one of demographics"),
    ({"during": []}, "questionnaires: unknown part(s) during"),
    ({"pre": [{"id": "a", "type": "text", "text": "Q", "colour": "red"}]}, "questionnaires.pre[0]: unknown key(s) colour"),
])
def test_bad_items_are_refused_naming_the_key(small_set, value, message):
    with pytest.raises(ValueError) as error:
        check_questionnaires(value)
    assert message in str(error.value)
    study = make_study(small_set, questionnaires=value)
    with pytest.raises(ValidationError):
        study.full_clean()


def test_demographics_block_gives_the_typical_items():
    items = check_questionnaires({"pre": [{"block": "demographics"}]})["pre"]
    assert [i["id"] for i in items] == ["age_band", "gender", "native_language", "hearing", "vision", "device"]
    assert [i["type"] for i in items] == ["single", "single", "text", "single", "single", "multiple"]


def test_questionnaires_before_and_after_the_trials_are_stored_and_exported(client, small_set):
    study = make_study(small_set, questionnaires=QUESTIONS, **SHORT)
    _, rater = enter(client, study)
    rater = consent(client, rater)
    assert rater.state == PRE_QUESTIONS
    page = home(client, rater).content.decode()
    assert "How old are you?" in page and "My headphones are good." in page and 'type="radio"' in page
    assert 'name="device"' in page and 'type="checkbox"' in page

    # Missing required answers: 400, the page again with the errors, nothing stored.
    refused = post(client, rater, {"age_band": "25-34"})
    assert refused.status_code == 400 and b"This field is required." in refused.content
    assert b'value="25-34"' in refused.content and b"checked" in refused.content  # the answer given is kept
    assert post(client, rater, {**PRE_ANSWERS, "age_band": "200"}).status_code == 400  # not an option
    assert not QuestionnaireAnswer.objects.exists()

    assert post(client, rater, PRE_ANSWERS).status_code == 302
    rater.refresh_from_db()
    assert rater.state == INSTRUCTIONS
    assert post(client, rater, {**PRE_ANSWERS, "gender": "male"}).status_code == 302  # a resubmit changes nothing
    client.post(reverse("rater_start", args=[rater.token]))
    rater.refresh_from_db()
    while (trial := next_trial(rater)) is not None and rater.state == TRIALS:
        assert answer(client, trial).status_code == 201
        rater.refresh_from_db()
    assert rater.state == POST_QUESTIONS and rater.finished_at is None
    assert "How many hours" in home(client, rater).content.decode()
    assert post(client, rater, {"hours": "25", "effort": "2"}).status_code == 400  # above max
    assert post(client, rater, {"hours": "2.5", "effort": "2"}).status_code == 302
    rater.refresh_from_db()
    assert rater.state == DONE and rater.finished_at is not None
    assert study.completion_code in home(client, rater).content.decode()

    frame = questionnaire_frame(study)
    assert list(frame.columns) == QUESTIONNAIRE_COLUMNS
    rows = {(r.questionnaire, r.question): (r.answer, r.value) for r in frame.itertuples()}
    assert len(frame) == 7 + 3
    assert rows["pre", "gender"][0] == "female" and math.isnan(rows["pre", "gender"][1])  # a choice: no number
    assert rows["pre", "native_language"][0] == "German"
    assert rows["pre", "device"][0] == "desktop;headphones"  # in the item's option order
    assert rows["pre", "headphones_quality"] == ("Agree", 4.0)
    assert rows["post", "hours"] == ("2.5", 2.5)
    assert rows["post", "comments"][0] == ""  # optional, left empty: a row all the same
    assert rows["post", "effort"] == ("a bit", 2.0)
    assert list(frame["questionnaire"]) == ["pre"] * 7 + ["post"] * 3
    text = dict(zip(frame["question"], frame["question_text"]))
    assert text["headphones_quality"] == "My headphones are good." and text["age_band"] == "How old are you?"
    assert set(frame["rater"]) == {"r000"}


def test_questionnaire_csv_is_staff_only_and_is_the_frame(client, small_set):
    from django.contrib.auth.models import User

    study = make_study(small_set, questionnaires={"pre": [LIKERT]}, **SHORT)
    _, rater = enter(client, study)
    rater = consent(client, rater)
    post(client, rater, {"headphones_quality": "2"})
    url = reverse("study_questionnaires", args=[study.slug])
    assert client.get(url).status_code == 302  # to the login page
    User.objects.create_user("staff", password="pw-staff-123", is_staff=True)
    client.login(username="staff", password="pw-staff-123")
    response = client.get(url)
    assert response["Content-Type"] == "text/csv; charset=utf-8"
    assert response.content.decode() == questionnaire_frame(study).to_csv(index=False)
    assert ",pre,headphones_quality,My headphones are good.,Disagree,2.0,likert," in response.content.decode()


def test_an_answer_listed_in_screen_out_ends_the_study_with_the_screenout_code(client, small_set):
    pre = [{"id": "hearing", "type": "single", "text": "Hearing impairment?", "options": ["no", "yes"],
            "screen_out": ["yes"]}]
    study = make_study(small_set, questionnaires={"pre": pre}, screenout_code="SCREEN9", **SHORT)
    _, rater = enter(client, study)
    rater = consent(client, rater)
    post(client, rater, {"hearing": "yes"})
    rater.refresh_from_db()
    assert rater.state == ENDED
    page = home(client, rater).content.decode()
    assert "SCREEN9" in page and study.completion_code not in page
    _, other = enter(client, study, "p2")
    other = consent(client, other)
    post(client, other, {"hearing": "no"})
    other.refresh_from_db()
    assert other.state == INSTRUCTIONS


def test_without_questionnaires_the_flow_is_unchanged(client, small_set):
    study = make_study(small_set, **SHORT)
    _, rater = enter(client, study)
    assert consent(client, rater).state == INSTRUCTIONS
    assert post(client, rater, {}).status_code == 302  # not on a questionnaire: back home, nothing stored
    assert questionnaire_frame(study).empty and list(questionnaire_frame(study).columns) == QUESTIONNAIRE_COLUMNS


def test_raters_on_a_questionnaire_page_count_as_in_progress(client, small_set):
    from evalsite.studies.dashboard import study_summary

    study = make_study(small_set, questionnaires=QUESTIONS, **SHORT)
    _, rater = enter(client, study)
    consent(client, rater)
    _, other = enter(client, study, "p2")
    assert study_summary(study)["raters"]["in_progress"] == 2


def test_one_answer_items_refuse_several_values_and_formula_text_is_exported_inert(client, small_set):
    study = make_study(small_set, questionnaires={"post": POST, "pre": [{"block": "demographics"}]}, **SHORT)
    _, rater = enter(client, study)
    rater = consent(client, rater)
    # Django's form reads the last of repeated values; a single-answer item must refuse them instead.
    refused = post(client, rater, {**PRE_ANSWERS, "gender": ["female", "male"]})
    assert refused.status_code == 400 and b"Give one answer here." in refused.content
    assert post(client, rater, {**PRE_ANSWERS, "native_language": ["German", "French"]}).status_code == 400
    assert not QuestionnaireAnswer.objects.exists()
    typed = '=HYPERLINK("http://evil.example","x")'
    assert post(client, rater, {**PRE_ANSWERS, "native_language": typed}).status_code == 302
    assert QuestionnaireAnswer.objects.get(question="native_language").answer == typed  # stored as typed
    frame = questionnaire_frame(study)
    exported = dict(zip(frame["question"], frame["answer"]))
    assert exported["native_language"] == "'" + typed and exported["gender"] == "female"


def test_every_text_cell_of_the_questionnaire_export_is_inert_and_numbers_stay_numbers(small_set):
    """An answer to an item no longer in the config has no type to say it is not free text; option values
    and question texts are the researcher's. Plain numbers (-1.5) are not formulas and stay as they are."""
    from evalsite.studies.export import spreadsheet_text

    study = make_study(small_set, questionnaires={"pre": [{"block": "demographics"}]}, **SHORT)
    from evalsite.studies.simulate import simulate

    simulate(study, 1, seed=3)
    rater = study.raters.first()
    QuestionnaireAnswer.objects.create(rater=rater, questionnaire="pre", question="removed_q", position=99,
                                       answer="=cmd|' /C calc'!A0", value=None)
    exported = dict(zip(*(questionnaire_frame(study)[c] for c in ("question", "answer"))))
    assert exported["removed_q"] == "'=cmd|' /C calc'!A0"
    assert [spreadsheet_text(t) for t in ("-1.5", "+3", "-0x1", "@SUM(A1)", "-inf", "plain")] == \
        ["-1.5", "+3", "'-0x1", "'@SUM(A1)", "'-inf", "plain"]
