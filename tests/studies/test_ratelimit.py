"""The per-address entry limit (evalsite.studies.ratelimit): atomic, Retry-After, resumes uncounted."""
import threading
from concurrent.futures import ThreadPoolExecutor

import pytest
from django.db import connection
from django.test import RequestFactory
from django.urls import reverse

from evalsite.studies.models import EntryWindow
from evalsite.studies.ratelimit import allow_entry

from .factories import MINUTE_START, enter, make_study


@pytest.mark.django_db(transaction=True)
def test_180_concurrent_hits_let_exactly_120_through(settings):
    settings.VPL_ENTRY_RATE_PER_MINUTE = 120
    threads, per_thread = 30, 6
    start = threading.Barrier(threads)
    factory = RequestFactory()

    def hits(_):
        try:
            start.wait()
            return [allow_entry(factory.get("/s/x/", REMOTE_ADDR="203.0.113.7"), now=MINUTE_START + 15)
                    for _ in range(per_thread)]
        finally:
            connection.close()

    with ThreadPoolExecutor(threads) as pool:
        results = [wait for batch in pool.map(hits, range(threads)) for wait in batch]
    assert len(results) == 180 and results.count(0) == 120
    assert set(results) == {0, 45}  # refused hits are told to come back when the minute is over
    assert EntryWindow.objects.get(address="203.0.113.7").hits == 180


@pytest.mark.django_db
def test_a_new_minute_starts_a_new_count_and_old_rows_go(settings):
    settings.VPL_ENTRY_RATE_PER_MINUTE = 2
    request = RequestFactory().get("/s/x/", REMOTE_ADDR="198.51.100.4")
    assert [allow_entry(request, now=MINUTE_START + 59.5) for _ in range(3)] == [0, 0, 1]
    assert allow_entry(request, now=MINUTE_START + 60) == 0
    assert list(EntryWindow.objects.values_list("minute", "hits")) == [(int(MINUTE_START // 60) + 1, 1)]


def test_a_429_carries_retry_after(client, small_set, settings, entry_clock):
    settings.VPL_ENTRY_RATE_PER_MINUTE = 1
    study = make_study(small_set)
    assert enter(client, study, "A")[0].status_code == 302
    refused = enter(other_browser(), study, "B")[0]
    assert refused.status_code == 429 and refused["Retry-After"] == "45"  # the pinned clock is 15 s into its minute


def other_browser():
    from django.test import Client

    return Client()


def test_resumes_by_a_known_rater_are_not_counted(client, small_set, settings, entry_clock):
    settings.VPL_ENTRY_RATE_PER_MINUTE = 2
    study = make_study(small_set)
    assert enter(client, study, "A")[0].status_code == 302
    for _ in range(5):  # the same browser coming back to its own rater: never refused, never counted
        assert enter(client, study, "A")[0].status_code == 302
    assert EntryWindow.objects.get().hits == 1
    stranger = other_browser()  # another browser naming A is not known: counted (then it knows A)
    assert enter(stranger, study, "A")[0].status_code == 302
    assert EntryWindow.objects.get().hits == 2
    assert enter(other_browser(), study, "B")[0].status_code == 429  # the limit's worth was used
    assert enter(client, study, "A")[0].status_code == 302  # known raters still resume
    assert enter(stranger, study, "A")[0].status_code == 302
    url = reverse("study_entry", args=[study.code])
    assert client.get(url, {"invite": "nope"}).status_code == 429  # invalid links are counted
