"""The rater and its study in one plain-SQL read (evalsite/studies/plain_sql.py), against the ORM's
``select_related``."""
import pytest

from evalsite.studies.models import Rater
from evalsite.studies.plain_sql import rater_with_study

from .factories import enter, make_study, to_trials


@pytest.fixture
def rater(client, small_set):
    _, rater = enter(client, make_study(small_set, practice=0, instructed_per_session=0, repeats=0))
    return to_trials(client, rater)


def test_rater_with_study_builds_what_the_orm_reads(rater):
    ours = rater_with_study(rater.token)
    theirs = Rater.objects.select_related("study").get(token=rater.token)
    for field in Rater._meta.concrete_fields:
        assert getattr(ours, field.attname) == getattr(theirs, field.attname), field.name
    for field in type(theirs.study)._meta.concrete_fields:
        assert getattr(ours.study, field.attname) == getattr(theirs.study, field.attname), field.name
    assert rater_with_study("no-such-token") is None


def test_rater_with_trial_reads_the_rater_and_only_its_own_trial(rater):
    """A submit's one read of the rater and the trial it answers (evalsite/studies/assignment.py): the
    rater as rater_with_study reads it, the trial's row as RaterTrials reads it alone; another rater's
    trial, or no such rater, reads as None."""
    from evalsite.studies.assignment import RaterTrials, rater_with_trial

    trial = rater.trials.order_by("index").first()
    ours, row, listed = rater_with_trial(rater.token, trial.pk)
    theirs = rater_with_study(rater.token)
    for field in Rater._meta.concrete_fields:
        assert getattr(ours, field.attname) == getattr(theirs, field.attname), field.name
    assert ours.study.pk == theirs.study.pk and ours.study.config == theirs.study.config
    alone = RaterTrials(theirs)
    position = alone.position(trial.pk)
    alone.get(position)
    assert row == tuple(alone._row(position)[0]) + tuple(alone._row(position)[1]) + (alone._row(position)[2],)
    assert [r[:2] for r in listed] == [r[:2] for r in alone._rows] and len(listed) > 2   # ids and sessions
    assert [r[2:] for r in listed] == [(None, None, None)] * len(listed)   # nothing answered yet
    seeded = RaterTrials(ours, [row], listed)
    assert seeded.with_stimuli(position).pk == trial.pk and seeded.next_position() == 0
    from django.test import Client

    second = Client()
    other = to_trials(second, enter(second, rater.study, pid="p2")[1])
    foreign = other.trials.first()
    assert other.pk != rater.pk
    assert rater_with_trial(rater.token, foreign.pk)[1] is None
    assert rater_with_trial("no-such-token", trial.pk) == (None, None, None)
