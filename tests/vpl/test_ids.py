"""Opaque ids and the <opaque:...> URL converter: what the resolver lets through to a view."""
import re

import pytest
from django.urls import Resolver404, resolve, reverse

from vpl.ids import MAX_LENGTH, is_opaque_id, opaque_id


def test_opaque_id_is_22_urlsafe_characters_and_fits_the_column():
    ids = {opaque_id() for _ in range(200)}
    assert len(ids) == 200
    assert all(re.fullmatch(r"[A-Za-z0-9_-]{22}", i) for i in ids)  # 16 bytes -> ceil(16 * 4 / 3) characters
    assert MAX_LENGTH == 32 and all(is_opaque_id(i) for i in ids)


@pytest.mark.parametrize("value, ok", [("a", True), ("A-b_9", True), ("x" * 32, True), ("x" * 33, False),
                                       ("", False), ("a.b", False), ("a b", False), ("é", False), ("a=", False)])
def test_is_opaque_id(value, ok):
    assert is_opaque_id(value) is ok


@pytest.mark.parametrize("path", ["/m/{}", "/m/{}.mp4", "/s/{}/", "/r/{}/", "/r/{}/consent", "/r/{}/t/{}/answer",
                                  "/research/stimuli/demo/{}/"])
def test_every_id_in_a_url_goes_through_the_converter(path):
    good = path.format(*["x" * 32] * path.count("{}"))
    ids = {k: v for k, v in resolve(good).kwargs.items() if k not in ("ext", "name")}
    assert len(ids) == path.count("{}") and all(v == "x" * 32 for v in ids.values())
    for bad in ("x" * 33, "a%20b", "%C3%A9", "a%2Fb"):
        with pytest.raises(Resolver404):
            resolve(path.format(*[bad] * path.count("{}")))


def test_reverse_round_trips_a_generated_id():
    sid = opaque_id()
    assert reverse("stimulus_media", args=[sid]) == f"/m/{sid}"
    assert resolve(f"/m/{sid}").kwargs == {"stimulus_id": sid}


def test_no_id_starts_with_a_dash():
    """A spreadsheet reads a cell starting with '-' as a formula and a command line as an option: without
    the check, 1 id in 64 started with one (about 156 of these 10,000)."""
    ids = [opaque_id() for _ in range(10_000)]
    assert not [i for i in ids if i.startswith("-")]
    assert sum(i.startswith("_") for i in ids) > 50   # the rest of the alphabet is still drawn from
