"""manage.py simulate_raters: seeded raters through the real endpoints recover the effect model."""
import json
import re
import uuid

import pytest
from django.core.management import CommandError, call_command

from evalsite.studies.export import preferences_frame, ratings_frame
from evalsite.studies.models import Response
from evalsite.studies.simulate import EffectModel, parse_pairs, simulate

from .factories import make_stimulus_set, make_study

QUIET = {"practice": 0, "instructed_per_session": 0, "repeats": 0}


def test_rating_means_follow_the_effect_model(db, capsys):
    stimulus_set = make_stimulus_set("sim", speakers=2, sentences=5, mismatched=False)  # 80 stimuli
    study = make_study(stimulus_set, **QUIET)
    call_command("simulate_raters", study.slug, "--raters", "2", "--seed", "9", "--noise-sd", "0.3",
                 "--rater-sd", "0.1", "--means", "no_head=1.0,original=4.0")
    summary = json.loads(capsys.readouterr().out)
    assert summary["states"] == {"done": 2} and summary["answers"] == 160 and summary["errors"] == 0
    means = ratings_frame(study).groupby("condition").score.mean()
    assert abs(means["original"] - 4.0) < 0.25 and abs(means["no_head"] - 1.0) < 0.25
    assert abs(means["separate"] - 2.95) < 0.25


def test_preference_rates_follow_the_effect_model_and_reruns_are_reproducible(small_set):
    study = make_study(small_set, kind="preference", **QUIET)
    effect = EffectModel(preferences={"jdbn3-separate": 1.0, "original-separate": 0.0, "original-jdbn3": 1.0})
    runs = simulate(study, 2, effect, seed=1)
    frame = preferences_frame(study)
    wins = {pair: (group.chosen == pair.split("-")[0]).mean() for pair, group in frame.groupby("pair")}
    assert wins == {"jdbn3-separate": 1.0, "original-separate": 0.0, "original-jdbn3": 1.0}
    assert Response.objects.filter(trial__rater__study=study).count() == sum(len(r.answers) for r in runs) == 24
    again = make_study(small_set, kind="preference", slug="again", **QUIET)
    simulate(again, 2, effect, seed=1)
    assert list(preferences_frame(again).chosen_side) == list(frame.chosen_side)


@pytest.mark.django_db(transaction=True)
def test_over_http_against_a_live_server(live_server, small_set):
    study = make_study(small_set, kind="preference", **QUIET)
    runs = simulate(study, 2, seed=2, base_url=live_server.url, workers=2)
    assert [r.state for r in runs] == ["done", "done"]
    stored = set(Response.objects.filter(trial__rater__study=study).values_list("trial_id", "key"))
    assert stored == {(t, uuid.UUID(k)) for r in runs for t, k in r.answers}


def test_bad_effect_options_are_refused_by_name(small_set):
    study = make_study(small_set)
    with pytest.raises(CommandError, match="expected NAME=VALUE, got 'original'"):
        call_command("simulate_raters", study.slug, "--means", "original")
    assert parse_pairs("a=1, b=2.5") == {"a": 1.0, "b": 2.5}
    for args, message in ((["--raters", "-1"], "--raters: must be in 1..100000, got -1"),
                          (["--lapse", "nan"], "--lapse: must be a finite number in 0..1, got 'nan'"),
                          (["--noise-sd", "x"], "--noise-sd: must be a number, got 'x'")):
        with pytest.raises(CommandError, match=re.escape(message)):
            call_command("simulate_raters", study.slug, *args)
    assert not Response.objects.exists()


def test_simulated_raters_answer_on_the_studys_own_scale_and_follow_its_checks(small_set):
    from evalsite.studies.models import Response

    scale = {"min": 1, "max": 7, "step": 1, "labels": ["awful", "superb"]}
    study = make_study(small_set, scale=scale, instructed_per_session=2, conditions=["original", "jdbn3", "separate"],
                       max_playback_failures=0)
    runs = simulate(study, 2, EffectModel(means={"original": 5.0}, lapse=0.0), seed=5)
    assert {r.state for r in runs} == {"done"} and not any(r.errors for r in runs)
    answers = Response.objects.filter(trial__rater__study=study)
    scores = set(answers.values_list("score", flat=True))
    assert scores <= {1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0} and len(scores) > 2
    checks = answers.filter(trial__attention_check="instructed")
    assert checks.count() == 2 * 2 * 2 and set(checks.values_list("attention_passed", flat=True)) == {True}
