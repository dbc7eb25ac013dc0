"""The staff page that creates a study from an uploaded study file (research/study-file/)."""
import re

from django.contrib.auth.models import User
from django.core.files.uploadedfile import SimpleUploadedFile
from django.urls import reverse

from evalsite.studies.models import Study

from .factories import enter

FILE = """\
study: uploaded
title: Uploaded study
kind: preference
design:
  stimulus_set: small
  conditions: [original, jdbn3]
  preference:
    pairs:
    - [original, jdbn3]
    sentences: 0
"""


def staff(client):
    User.objects.create_user("staff", password="pw-staff-123", is_staff=True)
    client.login(username="staff", password="pw-staff-123")
    return client


def upload(client, text, name="study.yaml"):
    return client.post(reverse("study_upload"), {"study_file": SimpleUploadedFile(name, text.encode())})


def test_only_staff_reach_the_page(client, small_set):
    for response in (client.get(reverse("study_upload")), upload(client, FILE)):
        assert response.status_code == 302 and response["Location"].startswith("/admin/login/")
    User.objects.create_user("rater", password="pw-rater-123")
    client.login(username="rater", password="pw-rater-123")
    assert upload(client, FILE).status_code == 302
    assert not Study.objects.exists()


def test_a_valid_file_creates_the_study_and_lands_on_its_dashboard(client, small_set):
    response = upload(staff(client), FILE)
    study = Study.objects.get(slug="uploaded")
    assert response.status_code == 302 and response["Location"] == reverse("study_dashboard", args=["uploaded"]) + "?loaded=created"
    page = client.get(response["Location"]).content.decode()
    assert f"Study file loaded: created. Design {study.file_versions.get().design_hash}." in page
    assert study.kind == "preference" and study.config["pairs"] == [["original", "jdbn3"]]
    assert study.file_versions.get().text == FILE
    # Pasting works too, and a second load of a changed title is an update.
    response = client.post(reverse("study_upload"), {"text": FILE.replace("Uploaded study", "Renamed")})
    assert response["Location"].endswith("?loaded=updated") and Study.objects.get(slug="uploaded").title == "Renamed"


def test_problems_are_shown_under_the_line_they_refer_to(client, small_set):
    bad = FILE.replace("- [original, jdbn3]", "- [original, original]").replace("sentences: 0", "sentences: -1")
    response = upload(staff(client), bad)
    assert response.status_code == 400
    page = response.content.decode()
    rows = re.findall(r'<tr class="bad" id="line-(\d+)"><td class="num">\d+</td><td><pre>(.*?)</pre></td></tr>\n'
                      r'<tr class="message"><td></td><td>&uarr; (.*?)</td></tr>', page)
    assert rows == [
        ("9", "    - [original, original]", "design.preference.pairs[0]: must be two different condition names, got [&#x27;original&#x27;, &#x27;original&#x27;]"),
        ("10", "    sentences: -1", "design.preference.sentences: must be a whole number 0..100000, got -1"),
    ]
    assert not Study.objects.exists()


def test_database_problems_and_frozen_designs_are_shown_too(client, small_set):
    staff(client)
    page = upload(client, FILE.replace("stimulus_set: small", "stimulus_set: other")).content.decode()
    assert 'id="line-5"' in page and "no stimulus set named &#x27;other&#x27;" in page
    upload(client, FILE)
    enter(client, Study.objects.get(slug="uploaded"), "p1")
    response = upload(client, FILE.replace("sentences: 0", "sentences: 2"))
    assert response.status_code == 400
    assert re.search(r'id="line-10".*?design.preference.sentences: study uploaded has 1 rater\(s\)', response.content.decode(), re.S)


def test_empty_and_non_utf8_uploads_are_refused_with_a_message(client, db):
    staff(client)
    response = client.post(reverse("study_upload"), {"text": "  "})
    assert response.status_code == 400 and "choose a study file" in response.content.decode()
    response = client.post(reverse("study_upload"), {"study_file": SimpleUploadedFile("x.yaml", b"\xff\xfe study: x")})
    assert response.status_code == 400 and "x.yaml: not UTF-8 text (byte 0)" in response.content.decode()


def tone(path, frequency):
    import subprocess

    subprocess.run(["ffmpeg", "-v", "error", "-y", "-f", "lavfi", "-i", f"sine=frequency={frequency}:duration=0.5",
                    str(path)], check=True)
    return path.read_bytes()


def test_a_manifest_with_its_media_is_imported_into_the_files_set_first(client, db, settings, tmp_path):
    settings.STIMULI_ROOT = tmp_path / "served"
    # Paths in a subfolder, as in docs/own-study.md: the uploaded files are put where the manifest says.
    manifest = "file,condition,item,note\n" + "".join(
        f"media/{item}-{c}.wav,{c},{item},made by ffmpeg\n" for item in ("i1", "i2") for c in ("low", "high"))
    media = [SimpleUploadedFile(f"{item}-{c}.wav", tone(tmp_path / f"{item}-{c}.wav", 300 if c == "low" else 900))
             for item in ("i1", "i2") for c in ("low", "high")]
    text = FILE.replace("stimulus_set: small", "stimulus_set: tones").replace("[original, jdbn3]", "[low, high]")
    response = staff(client).post(reverse("study_upload"), {
        "study_file": SimpleUploadedFile("tones.yaml", text.encode()),
        "manifest": SimpleUploadedFile("manifest.csv", manifest.encode()), "media": media})
    assert response.status_code == 302, response.content.decode()
    study = Study.objects.get(slug="uploaded")
    stimuli = study.stimulus_set.stimuli
    assert study.stimulus_set.name == "tones" and stimuli.count() == 4
    assert set(stimuli.values_list("media_kind", flat=True)) == {"audio"}
    assert stimuli.get(item="i1", condition="low").attributes == {"note": "made by ffmpeg"}


def test_a_bad_manifest_line_is_named_and_no_study_is_made(client, db, settings, tmp_path):
    settings.STIMULI_ROOT = tmp_path / "served"
    text = FILE.replace("stimulus_set: small", "stimulus_set: tones")
    response = staff(client).post(reverse("study_upload"), {
        "study_file": SimpleUploadedFile("tones.yaml", text.encode()),
        "manifest": SimpleUploadedFile("manifest.csv", b"file,condition,item\nmissing.wav,low,\n")})
    assert response.status_code == 400
    page = response.content.decode()
    assert "the manifest could not be imported:" in page and "line 2" in page and "item" in page
    assert "/tmp/" not in page  # the server's upload folder is not shown
    assert not Study.objects.exists()


def test_a_set_name_that_is_not_a_slug_is_refused_before_any_file_is_written(client, db, settings, tmp_path):
    # It once wrote <name>.json outside MEDIA_ROOT, then stored a set whose name broke every research page.
    from stimuli.models import StimulusSet

    settings.MEDIA_ROOT, settings.STIMULI_ROOT = tmp_path / "media", tmp_path / "served"
    before = set(tmp_path.rglob("*"))
    staff(client)
    for name in ("../../escaped", "a/b", "My Voices", "v" * 300):
        text = FILE.replace("stimulus_set: small", f"stimulus_set: '{name}'")
        response = client.post(reverse("study_upload"), {
            "study_file": SimpleUploadedFile("study.yaml", text.encode()),
            "manifest": SimpleUploadedFile("manifest.csv", b"file,condition,item\nx.wav,low,i1\n"),
            "media": [SimpleUploadedFile("x.wav", b"RIFF")]})
        assert response.status_code == 400, name
        assert "design.stimulus_set" in response.content.decode() and "not a stimulus set name" in response.content.decode()
    assert not StimulusSet.objects.exists() and not Study.objects.exists()
    assert set(tmp_path.rglob("*")) == before and not (tmp_path.parent / "escaped.json").exists()


def upload_tones(client, tmp_path, manifest, media):
    text = FILE.replace("stimulus_set: small", "stimulus_set: tones").replace("[original, jdbn3]", "[low, high]")
    if not User.objects.filter(is_staff=True).exists():
        staff(client)
    return client.post(reverse("study_upload"), {
        "study_file": SimpleUploadedFile("tones.yaml", text.encode()),
        "manifest": SimpleUploadedFile("manifest.csv", manifest.encode()), "media": media})


def test_a_manifest_may_not_name_files_outside_its_upload(client, db, settings, tmp_path):
    """Absolute paths and .. would import whatever the server holds there (red-team finding): refused,
    naming the line, with nothing imported and no study made."""
    from stimuli.models import Stimulus

    settings.STIMULI_ROOT = tmp_path / "served"
    outside = {c: tone(tmp_path / f"server-{c}.wav", 300 if c == "low" else 900) and tmp_path / f"server-{c}.wav"
               for c in ("low", "high")}
    depth = "../" * 12
    manifest = (f"file,condition,item\n{outside['low']},low,i1\n{depth}{str(outside['high']).lstrip('/')},high,i1\n"
                f"~/x.wav,low,i2\n")
    response = upload_tones(client, tmp_path, manifest, [])
    assert response.status_code == 400
    page = response.content.decode()
    for line in (2, 3, 4):
        assert f"line {line}, field file:" in page and "a manifest uploaded here names the files uploaded" in page
    assert not Stimulus.objects.exists() and not Study.objects.exists()


def test_two_manifest_paths_with_one_file_name_are_refused_not_given_one_upload(client, db, settings, tmp_path):
    """Uploads are matched to the manifest by name: m3/s1.wav and f3/s1.wav would both have received the
    last upload named s1.wav, two conditions stored from one file (red-team finding)."""
    from stimuli.models import Stimulus

    settings.STIMULI_ROOT = tmp_path / "served"
    low, high = tone(tmp_path / "a.wav", 300), tone(tmp_path / "b.wav", 900)
    manifest = "file,condition,item\nlow/s1.wav,low,i1\nhigh/s1.wav,high,i1\n"
    response = upload_tones(client, tmp_path, manifest, [SimpleUploadedFile("s1.wav", low),
                                                         SimpleUploadedFile("s1.wav", high)])
    assert response.status_code == 400
    page = response.content.decode()
    assert "line 3, field file: high/s1.wav: another line names a file &#x27;s1.wav&#x27; too" in page
    assert "two uploaded files are named &#x27;s1.wav&#x27;" in page
    assert not Stimulus.objects.exists() and not Study.objects.exists()


def test_uploaded_names_with_spaces_match_the_manifest_and_no_server_folder_is_shown(client, db, settings, tmp_path):
    settings.STIMULI_ROOT = tmp_path / "served"
    names = {(item, c): f"{item} {c} (v2).wav" for item in ("i1", "i2") for c in ("low", "high")}
    manifest = "file,condition,item\n" + "".join(f"media/{name},{c},{item}\n" for (item, c), name in names.items())
    media = [SimpleUploadedFile(name, tone(tmp_path / f"{item}{c}.wav", 300 if c == "low" else 900))
             for (item, c), name in names.items()]
    response = upload_tones(client, tmp_path, manifest, media)
    assert response.status_code == 302, response.content.decode()
    assert Study.objects.get(slug="uploaded").stimulus_set.stimuli.count() == 4
    response = upload_tones(client, tmp_path, "file,condition,item\n.,low,i9\n", [])
    assert response.status_code == 400 and "/tmp" not in response.content.decode()
