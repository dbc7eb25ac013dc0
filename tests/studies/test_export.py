"""The tidy export (ratings_frame, preferences_frame and the staff export view)."""
import io
import json

import pandas as pd
from django.contrib.auth.models import User
from django.urls import reverse

from evalsite.studies.export import PLAYBACK_COLUMNS, PREFERENCE_COLUMNS, RATING_COLUMNS, preferences_frame, ratings_frame
from evalsite.studies.models import Response, Trial
from evalsite.studies.simulate import EffectModel, simulate

from .factories import make_study


def test_ratings_frame_is_one_row_per_answered_trial_in_the_contract_format(small_set):
    study = make_study(small_set, practice=2, max_playback_failures=0)  # simulated failures must not screen out
    simulate(study, 2, EffectModel(lapse=1.0, playback_failure=0.2), seed=4)
    frame = ratings_frame(study)
    assert list(frame.columns) == RATING_COLUMNS
    answered = Response.objects.filter(trial__rater__study=study, trial__session__gt=0)
    assert len(frame) == answered.count() == Trial.objects.filter(rater__study=study, session__gt=0).count()
    for row in frame.itertuples():
        response = answered.get(trial__rater__index=int(row.rater[1:]), trial__index=row.trial_index)
        stimulus = response.trial.stimulus
        assert (row.stimulus, row.condition, row.sentence, row.speaker, row.mismatched) == (
            stimulus.id, stimulus.condition, stimulus.sentence, stimulus.speaker, stimulus.mismatched)
        assert row.playback_failed == response.playback_failed
        assert pd.isna(row.score) if response.playback_failed else row.score == response.score
        assert row.seed == response.trial.rater.seed and len(row.design_hash) == 64
        assert row.attention_check == response.trial.attention_check
    checks = frame[frame.attention_check == "instructed"]
    assert (checks.attention_passed.dropna() == False).all()  # noqa: E712 - lapse=1: every check failed
    assert set(frame[frame.attention_check == ""].attention_passed) == {None}
    assert frame.session.min() == 1  # practice excluded
    assert list(ratings_frame(study, with_playback=True).columns) == RATING_COLUMNS + PLAYBACK_COLUMNS


def test_preferences_frame_names_pairs_and_chosen_conditions(small_set):
    study = make_study(small_set, kind="preference", allow_no_preference=True)
    simulate(study, 2, EffectModel(no_preference=0.3), seed=5)
    frame = preferences_frame(study)
    assert list(frame.columns) == PREFERENCE_COLUMNS
    assert set(frame.pair) == {"jdbn3-separate", "original-separate", "original-jdbn3"}
    for row in frame.itertuples():
        trial = Trial.objects.get(rater__study=study, rater__index=int(row.rater[1:]), index=row.trial_index)
        assert (row.left_stimulus, row.right_stimulus) == (trial.left_id, trial.right_id)
        assert (row.left, row.right) == (trial.left.condition, trial.right.condition)
        assert row.chosen_side == trial.response.side
        assert row.chosen == {"left": row.left, "right": row.right, "none": "none"}[row.chosen_side]
        assert set(row.pair.split("-")) == {row.left, row.right}
    assert "none" in set(frame.chosen)


def test_export_view_is_staff_only_and_serves_csv_and_json(client, small_set):
    study = make_study(small_set)
    simulate(study, 1, seed=1)
    url = reverse("study_export", args=[study.slug, "csv"])
    assert client.get(url).status_code == 302  # anonymous: to the login page
    User.objects.create_user("plain", password="pw-plain-123")
    client.login(username="plain", password="pw-plain-123")
    assert client.get(url).status_code == 302  # logged in but not staff
    User.objects.create_user("staff", password="pw-staff-123", is_staff=True)
    client.login(username="staff", password="pw-staff-123")
    csv = client.get(url)
    assert csv.status_code == 200 and csv["Content-Type"] == "text/csv; charset=utf-8"
    frame = pd.read_csv(io.StringIO(csv.content.decode()))
    assert list(frame.columns) == RATING_COLUMNS + PLAYBACK_COLUMNS
    assert len(frame) == len(ratings_frame(study))
    rows = json.loads(client.get(reverse("study_export", args=[study.slug, "json"])).content)
    assert len(rows) == len(frame) and rows[0]["study"] == study.slug
    assert client.get(reverse("study_export", args=[study.slug, "xlsx"])).status_code == 404
    assert client.get(reverse("study_export", args=["nope", "csv"])).status_code == 404


def test_frames_carry_item_kind_and_the_file_display_names(small_set):
    from evalsite.studies.export import study_design
    from evalsite.studies.studyfile import study_design_hash

    conditions = [{"name": "jdbn3", "display": "Ours"}, {"name": "original", "display": "Real", "role": "reference"}]
    study = make_study(small_set, conditions=conditions, practice=0, max_playback_failures=0)
    simulate(study, 1, EffectModel(playback_failure=0.0), seed=2)
    frame = ratings_frame(study)
    assert set(frame.condition) == {"jdbn3", "original"}
    assert (frame.item == frame.sentence).all() and set(frame.kind) == {"rating"}
    assert dict(zip(frame.condition, frame.condition_display)) == {"jdbn3": "Ours", "original": "Real"}
    design = study_design(study)
    assert design == {"study": study.slug, "kind": "rating", "design_hash": study_design_hash(study), "conditions": [
        {"name": "jdbn3", "display": "Ours", "order": 0, "role": ""},
        {"name": "original", "display": "Real", "order": 1, "role": "reference"}], "options": {}}
    assert set(frame.design_hash) == {design["design_hash"]}


def test_without_a_condition_list_the_set_gives_it_in_first_appearance_order(small_set):
    from evalsite.studies.export import study_design
    from stimuli.models import Stimulus

    first = list(dict.fromkeys(Stimulus.objects.filter(stimulus_set=small_set).values_list("condition", flat=True)))
    names = [c["name"] for c in study_design(make_study(small_set))["conditions"]]
    assert names == first and len(names) == 8
    assert study_design(make_study(small_set, slug="x"))["conditions"][0] == {
        "name": first[0], "display": first[0], "order": 0, "role": ""}


def test_every_row_says_whether_its_numbers_are_synthetic(small_set):
    """The project's rule: synthetic data is labelled wherever its numbers appear, in the export files too."""
    study = make_study(small_set)
    simulate(study, 1, seed=4)
    frame = ratings_frame(study)
    assert set(frame.synthetic_corpus) == {small_set.corpus_synthetic}
    assert set(frame.simulated_rater) == {True}   # simulate's raters, ids sim-<seed>-<i>
    from evalsite.studies.models import Rater

    Rater.objects.filter(study=study).update(external_id="5a9d64f5f6dfdd0001eaa73d")
    type(small_set).objects.filter(pk=small_set.pk).update(corpus_synthetic=False)
    study.refresh_from_db()
    frame = ratings_frame(study)
    assert set(frame.simulated_rater) == {False} and set(frame.synthetic_corpus) == {False}
