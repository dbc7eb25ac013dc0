"""Answers sooner than the video(s) last (evalsite.studies.answers.too_fast): flagged or refused."""
from datetime import timedelta

from django.urls import reverse
from django.utils import timezone

from evalsite.studies.assignment import next_trial
from evalsite.studies.models import Response, Trial

from .factories import answer, enter, make_study, to_trials

# The factories' stimuli last 1.0 s each; the default tolerance is 300 ms.
WATCHED = [{"t": 100, "type": "play", "video": "main"}, {"t": 1150, "type": "ended", "video": "main"}]


def _served(client, study, pid="p1"):
    _, rater = enter(client, study, pid)
    rater = to_trials(client, rater)
    client.get(reverse("rater_home", args=[rater.token]))  # serves the trial page: stamps served_at
    return rater, next_trial(rater)


def _age(trial, seconds):
    Trial.objects.filter(pk=trial.pk).update(served_at=timezone.now() - timedelta(seconds=seconds))


def test_the_page_stamps_when_a_trial_was_first_served(client, small_set):
    rater, trial = _served(client, make_study(small_set, practice=0))
    first = trial.served_at
    assert first is not None and abs((timezone.now() - first).total_seconds()) < 60
    client.get(reverse("rater_home", args=[rater.token]))  # a reload does not restart the clock
    trial.refresh_from_db()
    assert trial.served_at == first


def test_an_answer_right_after_serving_is_flagged_and_a_watched_one_is_not(client, small_set):
    study = make_study(small_set, practice=0, instructed_per_session=0, repeats=0)
    rater, trial = _served(client, study)
    assert answer(client, trial, log=WATCHED).status_code == 201  # posted at once: < 1.0 s - 0.3 s
    assert Response.objects.get(trial=trial).too_fast
    later = next_trial(rater)
    client.get(reverse("rater_home", args=[rater.token]))
    _age(later, 0.8)  # 0.8 s >= 1.0 s - 0.3 s tolerance
    assert answer(client, later, log=WATCHED).status_code == 201
    assert not Response.objects.get(trial=later).too_fast


def test_a_log_that_does_not_show_the_whole_video_is_flagged(client, small_set):
    study = make_study(small_set, practice=0, instructed_per_session=0, repeats=0)
    rater, trial = _served(client, study)
    bad_logs = [
        [],  # no playback at all
        [{"t": 100, "type": "play", "video": "main"}],  # never ended
        [{"t": 100, "type": "play", "video": "main"}, {"t": 600, "type": "ended", "video": "main"}],  # 0.5 s
        [{"t": 100, "type": "play", "video": "A"}, {"t": 1200, "type": "ended", "video": "A"}],  # another video
        [{"t": True, "type": "play", "video": "main"}, {"t": 1200, "type": "ended", "video": "main"}],
    ]
    for log in bad_logs:
        trial = next_trial(rater)
        client.get(reverse("rater_home", args=[rater.token]))
        _age(trial, 60)
        assert answer(client, trial, log=log).status_code == 201
        assert Response.objects.get(trial=trial).too_fast, log


def test_a_trial_never_served_is_too_fast(client, small_set):
    _, rater = enter(client, make_study(small_set, practice=0, instructed_per_session=0, repeats=0))
    rater = to_trials(client, rater)  # the trial page was never loaded: a scripted POST
    trial = next_trial(rater)
    assert answer(client, trial, log=WATCHED).status_code == 201
    assert Response.objects.get(trial=trial).too_fast


def test_refuse_mode_answers_400_until_the_video_could_have_been_watched(client, small_set):
    study = make_study(small_set, practice=0, instructed_per_session=0, repeats=0, too_fast="refuse")
    rater, trial = _served(client, study)
    r = answer(client, trial, log=WATCHED)
    assert r.status_code == 400 and "sooner" in r.json()["error"]
    assert not Response.objects.filter(trial=trial).exists()
    _age(trial, 5)
    assert answer(client, trial, log=WATCHED).status_code == 201
    assert not Response.objects.get(trial=trial).too_fast


def test_a_preference_trial_needs_both_videos_watched(client, small_set):
    study = make_study(small_set, kind="preference", practice=0, instructed_per_session=0, repeats=0)
    rater, trial = _served(client, study)
    both = [{"t": 0, "type": "play", "video": "A"}, {"t": 1000, "type": "ended", "video": "A"},
            {"t": 1100, "type": "play", "video": "B"}, {"t": 2100, "type": "ended", "video": "B"}]
    _age(trial, 1.5)  # one video's worth, not two (2.0 s - 0.3 s)
    assert answer(client, trial, log=both).status_code == 201
    assert Response.objects.get(trial=trial).too_fast
    trial = next_trial(rater)
    client.get(reverse("rater_home", args=[rater.token]))
    _age(trial, 1.8)
    assert answer(client, trial, log=both).status_code == 201
    assert not Response.objects.get(trial=trial).too_fast
    trial = next_trial(rater)
    client.get(reverse("rater_home", args=[rater.token]))
    _age(trial, 60)
    assert answer(client, trial, log=both[:2]).status_code == 201  # B never played
    assert Response.objects.get(trial=trial).too_fast


def test_too_fast_is_exported_and_counted_on_the_dashboard(client, small_set):
    from evalsite.studies.dashboard import study_summary
    from evalsite.studies.export import ratings_frame

    study = make_study(small_set, practice=0, instructed_per_session=0, repeats=0)
    rater, trial = _served(client, study)
    answer(client, trial, log=WATCHED)
    frame = ratings_frame(study)
    assert frame["too_fast"].tolist() == [True]
    assert study_summary(study)["too_fast"] == 1


def test_a_mushra_page_needs_every_rated_stimulus_heard(client, db):
    from .factories import MUSHRA_CONDITIONS, make_item_set

    study = make_study(make_item_set(), kind="mushra", slug="timed-mushra", conditions=MUSHRA_CONDITIONS,
                       practice=0, sessions=1)
    rater, trial = _served(client, study)
    letters = [chr(ord("A") + i) for i in range(len(trial.stimuli))]
    heard = [{"t": 100 * (i + 1), "type": "heard", "video": letter} for i, letter in enumerate(letters)]

    def post(log):
        scores = [{"stimulus": s, "score": 50, "played": True} for s in trial.stimuli]
        return answer(client, trial, scores=scores, log=log)

    _age(trial, len(letters) * 0.95)  # each must be heard for a second (the factories' videos last 1 s)
    assert post(heard[:-1]).status_code == 201  # the last stimulus was never heard
    assert Response.objects.get(trial=trial).too_fast
    Response.objects.filter(trial=trial).delete()
    Trial.objects.filter(pk=trial.pk).update(served_at=timezone.now())
    assert post(heard).status_code == 201  # all heard, but sooner than hearing them takes
    assert Response.objects.get(trial=trial).too_fast
    Response.objects.filter(trial=trial).delete()
    _age(trial, len(letters) * 0.95)
    assert post(heard).status_code == 201
    assert not Response.objects.get(trial=trial).too_fast


def test_a_trial_read_with_its_stimuli_carries_their_durations_from_one_query(
        client, small_set, django_assert_num_queries):
    from stimuli.models import Stimulus

    from evalsite.studies.assignment import RaterTrials

    study = make_study(small_set, kind="preference", practice=0, instructed_per_session=0, repeats=0)
    rater, trial = _served(client, study)
    Stimulus.objects.filter(pk=trial.left_id).update(duration=2.5)
    Stimulus.objects.filter(pk=trial.right_id).update(duration=4.25)
    other = Trial.objects.filter(rater=rater).exclude(pk=trial.pk).order_by("index").last()
    Stimulus.objects.filter(pk=other.right_id).update(duration=7.0)
    with django_assert_num_queries(2):
        trials = RaterTrials(rater)
        shown = trials.with_stimuli(trials.position(trial.pk))
        assert (shown.stimulus, shown.left.duration, shown.right.duration) == (None, 2.5, 4.25)
    with django_assert_num_queries(0):   # already read: no second query for the same trial
        assert trials.with_stimuli(trials.position(trial.pk)).right.duration == 4.25
    with django_assert_num_queries(1):
        assert trials.with_stimuli(trials.position(other.pk)).right.duration == 7.0
