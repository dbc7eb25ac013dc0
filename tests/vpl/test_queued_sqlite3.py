"""The SQLite backend's writer queue (vpl.queued_sqlite3): who waits on it, for how long, and what is left
behind when a holder fails."""
import fcntl
import os
import signal
import sqlite3
import subprocess
import sys
import threading
import time

import pytest
from django.db import OperationalError, connection, connections, transaction

from stimuli.models import StimulusSet
from vpl.queued_sqlite3.base import WriterQueue

pytestmark = pytest.mark.django_db(transaction=True)


@pytest.fixture(autouse=True)
def sqlite_only():
    if connection.vendor != "sqlite":
        pytest.skip("the writer queue is SQLite's")


def queue_path():
    return f"{connection.settings_dict['NAME']}.writers"


class Holder:
    """The queue held from another open file, as another server process holds it."""

    def __enter__(self):
        self.fd = os.open(queue_path(), os.O_RDWR | os.O_CREAT)
        fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return self

    def __exit__(self, *exc):
        os.close(self.fd)


def committed_value(pk):
    """The row's corpus_id as another process reading the database file sees it (committed data only)."""
    other = sqlite3.connect(connection.settings_dict["NAME"])
    try:
        return other.execute("SELECT corpus_id FROM stimuli_stimulusset WHERE id = ?", [pk]).fetchone()[0]
    finally:
        other.close()


def in_thread(work):
    """Run work on its own connection in a thread; returns (thread, outcome dict)."""
    outcome = {}

    def run():
        try:
            outcome["value"] = work()
        except Exception as error:   # reported to the test, not lost in the thread
            outcome["error"] = error
        finally:
            connections.close_all()

    thread = threading.Thread(target=run)
    thread.start()
    return thread, outcome


@pytest.fixture
def row():
    return StimulusSet.objects.create(name="q", corpus_id="before", seed=1)


def test_the_backend_is_the_queued_one_with_a_queue_file_beside_the_database(row):
    assert connection.settings_dict["ENGINE"] == "vpl.queued_sqlite3"
    with transaction.atomic():
        StimulusSet.objects.filter(pk=row.pk).update(corpus_id="x")
    assert os.path.exists(queue_path())


@pytest.mark.parametrize("how", ["transaction", "autocommit statement", "autocommit batch"])
def test_a_write_waits_for_the_queue_and_goes_ahead_when_it_is_released(row, how):
    def write():
        if how == "transaction":
            with transaction.atomic():
                StimulusSet.objects.filter(pk=row.pk).update(corpus_id="after")
        elif how == "autocommit statement":
            StimulusSet.objects.filter(pk=row.pk).update(corpus_id="after")
        else:   # executemany outside a transaction: each row commits on its own
            with connection.cursor() as cursor:
                cursor.executemany("UPDATE stimuli_stimulusset SET corpus_id = %s WHERE id = %s",
                                   [("between", row.pk), ("after", row.pk)])

    with Holder():
        thread, outcome = in_thread(write)
        thread.join(0.5)
        assert thread.is_alive(), "the write did not wait for the queue"
        assert committed_value(row.pk) == "before"
        # reads do not queue
        assert StimulusSet.objects.get(pk=row.pk).corpus_id == "before"
    thread.join(10)
    assert not thread.is_alive() and "error" not in outcome
    assert committed_value(row.pk) == "after"


def test_a_queue_held_past_the_timeout_is_the_databases_locked_error_and_writes_nothing(row):
    def write():
        connection.ensure_connection()
        connection.queue.timeout = 0.3
        with transaction.atomic():
            StimulusSet.objects.filter(pk=row.pk).update(corpus_id="after")

    with Holder():
        started = time.monotonic()
        thread, outcome = in_thread(write)
        thread.join(10)
        waited = time.monotonic() - started
    assert isinstance(outcome.get("error"), OperationalError)   # the site's 503 (evalsite.middleware)
    assert "database is locked" in str(outcome["error"])
    assert waited >= 0.3
    assert committed_value(row.pk) == "before"


def probe_free():
    fd = os.open(queue_path(), os.O_RDWR | os.O_CREAT)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return True
    except BlockingIOError:
        return False
    finally:
        os.close(fd)


def test_the_queue_is_held_for_the_transaction_only_and_released_on_commit_and_on_rollback(row):
    with transaction.atomic():
        StimulusSet.objects.filter(pk=row.pk).update(corpus_id="inside")
        assert not probe_free()
    assert probe_free()
    with pytest.raises(ZeroDivisionError):
        with transaction.atomic():
            StimulusSet.objects.filter(pk=row.pk).update(corpus_id="rolled back")
            1 / 0
    assert probe_free()
    assert committed_value(row.pk) == "inside"


def test_a_holder_that_dies_releases_the_queue(row):
    holder = subprocess.Popen([sys.executable, "-c", (
        "import fcntl, os, sys, time\n"
        f"fd = os.open({queue_path()!r}, os.O_RDWR | os.O_CREAT)\n"
        "fcntl.flock(fd, fcntl.LOCK_EX)\n"
        "print('held', flush=True)\n"
        "time.sleep(60)\n")], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        assert not probe_free()
        os.kill(holder.pid, signal.SIGKILL)
        holder.wait(10)
        with transaction.atomic():
            StimulusSet.objects.filter(pk=row.pk).update(corpus_id="after")
    finally:
        holder.kill()
    assert committed_value(row.pk) == "after"


def test_waiters_take_turns_one_at_a_time(tmp_path):
    """Eight threads each add one to a counter with a read-then-write that would lose updates if two
    held the queue together."""
    path = str(tmp_path / "db.writers")
    counter = {"value": 0, "inside": 0, "most_inside": 0}

    def worker():
        queue = WriterQueue(path, timeout=30)
        for _ in range(50):
            queue.acquire()
            counter["inside"] += 1
            counter["most_inside"] = max(counter["most_inside"], counter["inside"])
            value = counter["value"]
            time.sleep(0)   # let another thread run while this one holds the queue
            counter["value"] = value + 1
            counter["inside"] -= 1
            queue.release()
        queue.close()

    threads = [threading.Thread(target=worker) for _ in range(8)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert counter["value"] == 400
    assert counter["most_inside"] == 1


@pytest.mark.parametrize("query, expected", [
    ("SELECT %s, %s", "SELECT ?, ?"),
    ("SELECT '100%%', '%%s' WHERE name LIKE %s", "SELECT '100%', '%s' WHERE name LIKE ?"),   # literals stay
    ("SELECT 1", "SELECT 1"),
])
def test_placeholders_are_converted_as_django_converts_them_and_remembered(query, expected):
    from django.db.backends.sqlite3.base import SQLiteCursorWrapper

    from vpl.queued_sqlite3.base import qmark_query

    assert qmark_query(query) == expected
    django_cursor = SQLiteCursorWrapper.__new__(SQLiteCursorWrapper)
    assert SQLiteCursorWrapper.convert_query(django_cursor, query) == expected
    hits = qmark_query.cache_info().hits
    assert qmark_query(str(query)) == expected and qmark_query.cache_info().hits == hits + 1


def test_statements_with_format_or_named_parameters_run_as_before(row):
    with connection.cursor() as cursor:
        cursor.execute("SELECT %s || '%%', corpus_id FROM stimuli_stimulusset WHERE id = %s", ["50", row.pk])
        assert cursor.fetchone() == ("50%", "before")
        cursor.execute("SELECT %(a)s + %(b)s", {"a": 1, "b": 2})
        assert cursor.fetchone() == (3,)
