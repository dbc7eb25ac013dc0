"""The staff pages over stimulus sets (stimulus_set_list, stimulus_set, stimulus_preview): what they list,
the preview player, and that nobody but staff reaches them."""
import csv

import pytest
from django.contrib.auth.models import User
from django.core.management import call_command
from django.urls import reverse

from stimuli.models import Stimulus

from .conftest import make_audio, make_video

pytestmark = pytest.mark.django_db


@pytest.fixture
def imported(settings, tmp_path):
    """An audio set (2 items x 2 conditions, with a speaker attribute) and a video set, both imported."""
    settings.MEDIA_ROOT = tmp_path / "media"
    settings.STIMULI_ROOT = settings.MEDIA_ROOT / "stimuli"
    with open(tmp_path / "audio.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["file", "condition", "item", "speaker"])
        for i, (item, condition) in enumerate([("p1", "natural"), ("p1", "tts"), ("p2", "natural"), ("p2", "tts")]):
            make_audio(tmp_path / f"a{i}.flac", 0.4 + 0.2 * i, 300 + 100 * i)
            writer.writerow([f"a{i}.flac", condition, item, f"spk{i % 2}"])
    make_video(tmp_path / "v.mp4", 0.5)
    (tmp_path / "video.csv").write_text("file,condition,item\nv.mp4,gesture,g1\n")
    call_command("import_stimuli", str(tmp_path / "audio.csv"), "--set", "voices")
    call_command("import_stimuli", str(tmp_path / "video.csv"), "--set", "gestures")
    return Stimulus.objects.filter(stimulus_set__name="voices"), Stimulus.objects.get(stimulus_set__name="gestures")


def login(client, staff):
    User.objects.create_user("u", password="pw-u-12345", is_staff=staff)
    client.login(username="u", password="pw-u-12345")
    return client


def urls(audio, video):
    one = audio.first()
    return [reverse("stimulus_set_list"), reverse("stimulus_set", args=["voices"]),
            reverse("stimulus_preview", args=["voices", one.id]), reverse("stimulus_preview", args=["gestures", video.id])]


def test_anonymous_visitors_raters_and_non_staff_users_are_sent_to_the_login(client, imported):
    from tests.studies.factories import enter, make_stimulus_set, make_study

    for url in urls(*imported):
        r = client.get(url)
        assert r.status_code == 302 and r["Location"].startswith("/admin/login/"), url
    enter(client, make_study(make_stimulus_set("small", speakers=2, sentences=2)), "rater1")  # a rater's session
    for url in urls(*imported):
        r = client.get(url)
        assert r.status_code == 302 and r["Location"].startswith("/admin/login/"), url
    login(client, staff=False)
    for url in urls(*imported):
        r = client.get(url)
        assert r.status_code == 302 and r["Location"].startswith("/admin/login/"), url


def test_the_set_page_lists_every_stimulus_with_its_attributes(client, imported):
    audio, video = imported
    login(client, staff=True)
    listing = client.get(reverse("stimulus_set_list")).content.decode()
    assert reverse("stimulus_set", args=["voices"]) in listing and reverse("stimulus_set", args=["gestures"]) in listing
    page = client.get(reverse("stimulus_set", args=["voices"])).content.decode()
    assert "4 stimuli in 2 items" in page and 'id="unequal"' not in page
    for s in audio:
        assert f"<td>{s.item}</td><td>{s.condition}</td><td>audio</td><td>{s.duration:.3f}</td>" in page
        assert f"<td>{s.size}</td>" in page and f'title="{s.checksum}"' in page
        assert f"speaker={s.attributes['speaker']}" in page
        assert reverse("stimulus_preview", args=["voices", s.id]) in page
    # A stimulus of another set is not previewed under this one.
    assert client.get(reverse("stimulus_preview", args=["voices", video.id])).status_code == 404
    assert client.get(reverse("stimulus_set", args=["nosuchset"])).status_code == 404


def test_the_preview_plays_audio_in_an_audio_player_and_video_in_a_video_player(client, imported):
    audio, video = imported
    login(client, staff=True)
    one = audio.first()
    page = client.get(reverse("stimulus_preview", args=["voices", one.id])).content.decode()
    assert f'<audio id="player" src="/m/{one.id}" controls' in page and "<video" not in page
    page = client.get(reverse("stimulus_preview", args=["gestures", video.id])).content.decode()
    assert f'<video id="player" src="/m/{video.id}" controls' in page
    assert client.get(f"/m/{one.id}")["Content-Type"] == "audio/wav"   # compressed audio is stored as PCM


def test_the_study_dashboard_links_its_stimulus_set(client, imported):
    from tests.studies.factories import make_stimulus_set, make_study

    study = make_study(make_stimulus_set("small", speakers=2, sentences=2))
    login(client, staff=True)
    page = client.get(reverse("study_dashboard", args=[study.slug])).content.decode()
    assert f'href="{reverse("stimulus_set", args=[study.stimulus_set.name])}"' in page
