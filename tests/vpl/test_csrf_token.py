"""vpl/csrf_token.py: a form token Django's CSRF middleware takes as its own, with a uniform mask."""
from collections import Counter

from django.http import HttpResponse
from django.middleware.csrf import CSRF_ALLOWED_CHARS, CsrfViewMiddleware, _unmask_cipher_token
from django.test import RequestFactory
from scipy import stats

from vpl.csrf_token import csrf_input, csrf_token

SECRET = "aB3dE6gH9jK2mN5pQ8sT1vW4yZ7bC0eF"


def page_request(cookie=SECRET):
    request = RequestFactory().get("/r/x/", HTTP_COOKIE=f"csrftoken={cookie}" if cookie else "")
    middleware = CsrfViewMiddleware(lambda r: HttpResponse())
    middleware.process_request(request)
    return request


def post_verdict(token, cookie=SECRET):
    """None when the middleware lets a POST with this cookie and X-CSRFToken through, else its 403."""
    request = RequestFactory().post("/r/x/answer/", HTTP_COOKIE=f"csrftoken={cookie}", HTTP_X_CSRFTOKEN=token)
    middleware = CsrfViewMiddleware(lambda r: HttpResponse())
    middleware.process_request(request)
    return middleware.process_view(request, lambda r: HttpResponse(), (), {})


def test_djangos_middleware_takes_the_token():
    request = page_request()
    token = csrf_token(request)
    assert len(token) == 64 and set(token) <= set(CSRF_ALLOWED_CHARS)
    assert _unmask_cipher_token(token) == SECRET
    assert post_verdict(token) is None
    assert not request.META.get("CSRF_COOKIE_NEEDS_UPDATE")   # the cookie is left as it is
    tampered = token[:40] + ("a" if token[40] != "a" else "b") + token[41:]
    assert post_verdict(tampered).status_code == 403
    assert post_verdict(token, cookie="Z" * 32).status_code == 403


def test_the_hidden_field_carries_a_fresh_mask_each_time():
    request = page_request()
    fields = [csrf_input(request) for _ in range(50)]
    tokens = [f.split('value="')[1].rstrip('">') for f in fields]
    assert fields[0].startswith('<input type="hidden" name="csrfmiddlewaretoken" value="')
    assert len(set(tokens)) == 50 and {_unmask_cipher_token(t) for t in tokens} == {SECRET}


def test_without_a_cookie_djangos_own_get_token_makes_the_secret():
    request = page_request(cookie=None)
    token = csrf_token(request)
    secret = request.META["CSRF_COOKIE"]
    assert len(secret) == 32 and _unmask_cipher_token(token) == secret
    assert request.META["CSRF_COOKIE_NEEDS_UPDATE"] is True   # so the response sets the cookie
    assert post_verdict(token, cookie=secret) is None


def test_the_mask_is_uniform_over_the_62_characters():
    """Reducing each random byte mod 62 would make 8 characters 25% more frequent than the others
    (256 = 4 x 62 + 8); the mask rejects those bytes."""
    request = page_request()
    counts = Counter()
    for _ in range(6000):
        counts.update(csrf_token(request)[:32])
    observed = [counts[c] for c in CSRF_ALLOWED_CHARS]
    assert sum(observed) == 6000 * 32
    assert stats.chisquare(observed).pvalue > 1e-4
