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
