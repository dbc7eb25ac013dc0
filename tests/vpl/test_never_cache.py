"""vpl/never_cache.py: the headers Django's never_cache sets, whatever the view's response already has."""
import asyncio
import time

import pytest
from django.http import HttpResponse
from django.test import RequestFactory
from django.utils.cache import add_never_cache_headers
from django.utils.http import http_date

from vpl.never_cache import never_cache


def djangos(**headers):
    response = HttpResponse("x", headers=headers)
    add_never_cache_headers(response)
    return response


@pytest.mark.parametrize("headers", [{}, {"Cache-Control": "public, max-age=600"}, {"Expires": "Thu, 01 Jan 1970 00:00:00 GMT"},
                                     {"Cache-Control": "no-transform", "Vary": "Cookie"}])
def test_the_headers_are_djangos(headers, monkeypatch):
    monkeypatch.setattr(time, "time", lambda: 1_800_000_000.7)   # one clock for both
    response = never_cache(lambda request: HttpResponse("x", headers=headers))(RequestFactory().get("/"))
    assert dict(response.headers) == dict(djangos(**headers).headers)
    if not headers:
        assert response["Cache-Control"] == "max-age=0, no-cache, no-store, must-revalidate, private"
        assert response["Expires"] == http_date(1_800_000_000) == "Fri, 15 Jan 2027 08:00:00 GMT"


def test_an_async_view_gets_djangos_decorator():
    async def view(request):
        return HttpResponse("x")

    wrapped = never_cache(view)
    response = asyncio.run(wrapped(RequestFactory().get("/")))
    assert response["Cache-Control"] == djangos()["Cache-Control"]


def test_the_view_keeps_its_name():
    def rater_page(request):
        return HttpResponse("x")

    assert never_cache(rater_page).__name__ == "rater_page"
