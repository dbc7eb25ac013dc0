"""The CMOS kind (evalsite/studies/kinds/cmos.py): the -3..+3 comparison scale beside the forced choice."""
import pytest
from django.urls import reverse

from evalsite.studies.assignment import next_trial
from evalsite.studies.export import SOURCE_COLUMNS, study_frame
from evalsite.studies.kinds import get_kind
from evalsite.studies.models import DONE, TRIALS

from .factories import answer, enter, make_study, paper_stimulus_dicts, to_trials

KIND = get_kind("cmos")


def test_the_seven_categories_run_from_a_much_better_to_b_much_better():
    config = KIND.full_config({})
    assert config["labels"][0] == "A much better" and config["labels"][3] == "About the same"
    assert config["labels"][6] == "B much better" and config["pairs"] == get_kind("preference").defaults()["pairs"]


def test_trial_lists_are_the_preference_kinds():
    stimuli = paper_stimulus_dicts(speakers=2, sentences=3)
    config = {"practice": 1, "instructed_per_session": 1, "repeats": 1, "sessions": 2, "sentences": 0}
    cmos = KIND.build_trials(stimuli, config, 11, 4)
    preference = get_kind("preference").build_trials(stimuli, config, 11, 4)
    assert [(t.left, t.right, t.attention_check, t.instructed_side) for t in cmos] == \
        [(t.left, t.right, t.attention_check, t.instructed_side) for t in preference]


@pytest.mark.parametrize("config, message", [
    ({"labels": ["A", "B"]}, "design.cmos.labels: must be a list of 7 texts"),
    ({"balance": "alternate"}, "design.cmos.balance"),
    ({"allow_no_preference": False}, "unknown cmos study option(s): allow_no_preference"),
])
def test_bad_options_are_refused_naming_the_key(config, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        KIND.full_config(config)


def test_scores_mean_how_much_better_the_right_stimulus_is_and_checks_are_scored(client, small_set):
    study = make_study(small_set, kind="cmos", slug="cmos", sentences=2, practice=0, sessions=1,
                       instructed_per_session=1, repeats=1)
    _, rater = enter(client, study, "c1")
    rater = to_trials(client, rater)
    trial = next_trial(rater)
    for bad in (4, -4, 1.5, "2", True):
        response = answer(client, trial, score=bad)
        assert response.status_code == 400 and "from -3 to 3" in response.json()["error"], bad
    given = {}
    while (trial := next_trial(rater)) is not None and rater.state == TRIALS:
        if trial.attention_check == "instructed":
            score = -3 if trial.instructed_side == "left" else 3  # as asked: passes
        elif trial.attention_check == "repeat":
            score = given[trial.repeat_of_id]  # the same score with the sides swapped: inconsistent
        else:
            score = [2, -1, 0, 3, -3, 1][len(given) % 6]
        assert answer(client, trial, score=score).status_code == 201
        given[trial.pk] = score
        rater.refresh_from_db()
    assert rater.state == DONE
    checks = {t.attention_check: t.response.attention_passed for t in rater.trials.exclude(attention_check="")}
    assert checks["instructed"] is True
    repeat = rater.trials.get(attention_check="repeat")
    assert checks["repeat"] is (given[repeat.repeat_of_id] == 0)  # only 0 equals its own negation
    frame = study_frame(study)
    assert list(frame.columns) == KIND.export_columns + SOURCE_COLUMNS and set(frame["kind"]) == {"cmos"}
    for row in frame.itertuples():
        expected = "right" if row.score > 0 else "left" if row.score < 0 else "none"
        assert row.chosen_side == expected
        assert row.chosen == {"right": row.right, "left": row.left, "none": "none"}[expected]


def test_page_has_two_players_and_seven_categories(client, small_set):
    study = make_study(small_set, kind="cmos", slug="cmos-page", practice=0, instructed_per_session=0)
    _, rater = enter(client, study, "c2")
    rater = to_trials(client, rater)
    trial = next_trial(rater)
    page = client.get(reverse("rater_home", args=[rater.token])).content.decode()
    assert 'id="play-a"' in page and 'id="play-b"' in page
    for i, value in enumerate(range(-3, 4)):
        assert f'data-score="{value}" id="ccr-{i}"' in page
    assert page.index(reverse("stimulus_media", args=[trial.left_id])) < page.index(
        reverse("stimulus_media", args=[trial.right_id]))
