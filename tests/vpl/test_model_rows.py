"""Rows without the ORM's compiler (vpl/model_rows.py) against the ORM: the same rows stored and the same
instances read back, on whichever database the suite runs."""
import uuid
from datetime import timedelta

import pytest
from django.db import IntegrityError, connection, transaction
from django.utils import timezone

from evalsite.studies.models import Rater, Response
from vpl.model_rows import insert, insert_and_update, update

from tests.studies.conftest import small_set  # noqa: F401 (a fixture)
from tests.studies.factories import enter, make_study, to_trials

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




def test_insert_and_update_writes_both_rows_as_insert_then_update_would(rater, django_assert_num_queries):
    """One statement on PostgreSQL (a data-modifying WITH), two elsewhere; the same rows either way."""
    first, second = rater.trials.order_by("index")[:2]
    other = Rater.objects.get(pk=rater.pk)
    now = timezone.now()
    one = 1 if connection.vendor == "postgresql" else 2
    for instance, trial, statements, write in (
            (rater, first, one, lambda r, a: insert_and_update(a, r, ("state", "last_seen", "log_bytes"))),
            (other, second, 2, lambda r, a: (insert(a), update(r, ("state", "last_seen", "log_bytes"))))):
        instance.state, instance.last_seen, instance.log_bytes = "break", now + timedelta(seconds=5), 4321
        instance.seed = 654321   # not named: must not be written
        new = Response(trial=trial, key=uuid.uuid4(), **FIELDS)
        with django_assert_num_queries(statements):
            write(instance, new)
        assert isinstance(new.pk, int) and not new._state.adding
        fresh = Rater.objects.get(pk=instance.pk)
        assert (fresh.state, fresh.last_seen, fresh.log_bytes) == ("break", now + timedelta(seconds=5), 4321)
        assert fresh.seed != 654321
    ours, theirs = (stored(Response.objects.get(trial=t).pk) for t in (first, second))
    differ = {name for name in ours if ours[name] != theirs[name]}
    assert differ <= {"id", "trial_id", "key", "created"}, {n: (ours[n], theirs[n]) for n in differ}


def test_insert_and_update_writes_neither_row_when_the_insert_breaks_a_constraint(rater):
    trial = rater.trials.order_by("index").first()
    insert(Response(trial=trial, key=uuid.uuid4(), **FIELDS))
    rater.log_bytes, before = 999_999, Rater.objects.get(pk=rater.pk).log_bytes
    with pytest.raises(IntegrityError), transaction.atomic():
        insert_and_update(Response(trial=trial, key=uuid.uuid4(), **FIELDS), rater, ("log_bytes",))
    assert Response.objects.filter(trial=trial).count() == 1
    assert Rater.objects.get(pk=rater.pk).log_bytes == before != 999_999


def test_a_stimulus_read_in_plain_sql_is_the_orms(small_set):
    from stimuli.models import Stimulus
    from stimuli.views import stimulus_by_id

    theirs = Stimulus.objects.filter(stimulus_set=small_set).first()
    ours = stimulus_by_id(theirs.pk)
    for field in Stimulus._meta.concrete_fields:
        assert getattr(ours, field.attname) == getattr(theirs, field.attname), field.name
    assert stimulus_by_id("x" * 22) is None
