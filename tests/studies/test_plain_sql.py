"""The hot path's plain SQL (evalsite/studies/plain_sql.py) against the ORM it stands in for: the same rows
stored, the same instances read back, on whichever database the suite runs."""
import uuid
from datetime import timedelta

import pytest
from django.db import IntegrityError, connection, transaction
from django.utils import timezone

from evalsite.studies.models import Rater, Response
from evalsite.studies.plain_sql import insert, rater_with_study, update

from .factories import enter, make_study, to_trials

FIELDS = {"score": 0.625, "side": "left", "playback_failed": False, "played_to_end": True,
          "response_time_ms": 1234, "page_time_ms": 98765, "attention_passed": None, "too_fast": True,
          "log": [{"type": "play", "video": "A", "t": 12.5}, {"type": "ended", "video": "A", "t": 4012}],
          "scores": [{"stimulus": "x", "score": 40.0, "played": True}]}


@pytest.fixture
def rater(client, small_set):
    _, rater = enter(client, make_study(small_set, practice=0, instructed_per_session=0, repeats=0))
    return to_trials(client, rater)


def stored(response_id):
    """Every column of the row as the database holds it, read by another route than the one that wrote it."""
    with connection.cursor() as cursor:
        cursor.execute("SELECT * FROM studies_response WHERE id = %s", [response_id])
        names = [c[0] for c in cursor.description]
        return dict(zip(names, cursor.fetchone()))


def test_insert_stores_what_create_stores_and_sets_the_new_primary_key(rater):
    first, second = rater.trials.order_by("index")[:2]
    before = timezone.now()
    ours = insert(Response(trial=first, key=uuid.uuid4(), **FIELDS))
    theirs = Response.objects.create(trial=second, key=uuid.uuid4(), **FIELDS)
    assert isinstance(ours.pk, int) and ours.pk != theirs.pk and not ours._state.adding
    a, b = stored(ours.pk), stored(theirs.pk)
    differ = {name for name in a if a[name] != b[name]}
    assert differ <= {"id", "trial_id", "key", "created"}, {n: (a[n], b[n]) for n in differ}
    assert a["trial_id"] == first.pk and before <= ours.created <= timezone.now()   # auto_now_add ran
    again = Response.objects.get(pk=ours.pk)
    for name in FIELDS:
        assert getattr(again, name) == FIELDS[name], name
    assert again.key == ours.key and again.created == ours.created


def test_insert_keeps_the_databases_constraints(rater):
    trial = rater.trials.order_by("index").first()
    insert(Response(trial=trial, key=uuid.uuid4(), **FIELDS))
    with pytest.raises(IntegrityError), transaction.atomic():
        insert(Response(trial=trial, key=uuid.uuid4(), **FIELDS))   # one answer per trial
    assert Response.objects.filter(trial=trial).count() == 1


def test_update_writes_the_named_fields_only_as_save_update_fields_does(rater):
    other = Rater.objects.get(pk=rater.pk)
    now = timezone.now()
    for instance, write in ((rater, lambda r: update(r, ("state", "last_seen", "log_bytes"))),
                            (other, lambda r: r.save(update_fields=["state", "last_seen", "log_bytes"]))):
        instance.state, instance.last_seen, instance.log_bytes = "break", now + timedelta(seconds=5), 777
        instance.seed = 123456   # not named: must not be written
        write(instance)
        fresh = Rater.objects.get(pk=instance.pk)
        assert (fresh.state, fresh.last_seen, fresh.log_bytes) == ("break", now + timedelta(seconds=5), 777)
        assert fresh.seed != 123456


def test_rater_with_study_builds_what_the_orm_reads(rater):
    ours = rater_with_study(rater.token)
    theirs = Rater.objects.select_related("study").get(token=rater.token)
    for field in Rater._meta.concrete_fields:
        assert getattr(ours, field.attname) == getattr(theirs, field.attname), field.name
    for field in type(theirs.study)._meta.concrete_fields:
        assert getattr(ours.study, field.attname) == getattr(theirs.study, field.attname), field.name
    assert rater_with_study("no-such-token") is None
