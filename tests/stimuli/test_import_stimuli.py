"""import_stimuli MANIFEST --set NAME on real media (espeak-ng speech, ffmpeg lavfi tones and videos):
what is stored, errors naming line and field, resume without duplicates (also after a kill), transcoding,
and padding to one size per item."""
import csv
import hashlib
import json
import logging
import os
import signal
import subprocess
import sys
import time
import wave
from pathlib import Path

import pytest
from django.core.management import CommandError, call_command

from stimuli import media
from stimuli.models import Stimulus, StimulusSet

from .conftest import AUDIO_CODECS, decoded, ffmpeg, make_audio, make_speech, make_video

pytestmark = pytest.mark.django_db
ROOT = Path(__file__).resolve().parents[2]
SENTENCES = {"s1": "The birch canoe slid on the smooth planks.", "s2": "Glue the sheet to the dark blue background."}
# Three "conditions" that differ in how the speech was made, so their files differ in length and size.
SPEEDS = {"slow": 130, "mid": 175, "fast": 230}


@pytest.fixture
def media_root(settings, tmp_path):
    settings.MEDIA_ROOT = tmp_path / "media"
    settings.STIMULI_ROOT = settings.MEDIA_ROOT / "stimuli"
    return settings.MEDIA_ROOT


def sha256(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def write_csv(path, rows, header=("file", "condition", "item", "voice")):
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        writer.writerows(rows)
    return path


@pytest.fixture(scope="module")
def speech_set(tmp_path_factory):
    """2 items x 3 conditions of espeak-ng speech, listed in a CSV with relative paths and an extra column."""
    folder = tmp_path_factory.mktemp("speech")
    (folder / "audio").mkdir()
    rows = []
    for item, text in SENTENCES.items():
        for condition, speed in SPEEDS.items():
            name = f"audio/{item}-{condition}.wav"
            make_speech(folder / name, text, speed=speed)
            rows.append((name, condition, item, f"en-{speed}"))
    return write_csv(folder / "manifest.csv", rows), rows


def import_(manifest, name="mine", *args):
    call_command("import_stimuli", str(manifest), "--set", name, *args)
    return {s.key: s for s in Stimulus.objects.filter(stimulus_set__name=name)}


def wav_seconds(path):
    with wave.open(str(path)) as w:
        return w.getnframes() / w.getframerate()


def test_a_speech_set_is_imported_stripped_padded_and_served_as_audio(media_root, speech_set, client, tmp_path,
                                                                        monkeypatch):
    manifest, rows = speech_set
    monkeypatch.chdir(tmp_path)  # relative paths resolve against the manifest's folder, not the cwd
    stimuli = import_(manifest)
    assert len(stimuli) == 6
    by_source = {(s.item, s.condition): s for s in stimuli.values()}
    folder = manifest.parent
    for name, condition, item, voice in rows:
        s = by_source[(item, condition)]
        assert s.media_kind == "audio" and s.attributes == {"voice": voice}
        assert s.source_checksum == sha256(folder / name)
        assert s.file_name == f"{s.id}.wav"
        assert s.duration == pytest.approx(wav_seconds(folder / name), abs=1e-3)
        served = media_root / "stimuli" / s.file_name
        assert sha256(served) == s.checksum and served.stat().st_size == s.size
        # The same speech comes out: padding and stripping touch no sample.
        assert decoded(served) == decoded(folder / name)
    for item in SENTENCES:
        sizes = {s.size for s in stimuli.values() if s.item == item}
        sources = {(folder / n).stat().st_size for n, _, i, _ in rows if i == item}
        assert len(sizes) == 1 and len(sources) == 3, "the sources differ in size, the served files do not"
    response = client.get(f"/m/{next(iter(stimuli.values())).id}")
    assert response.status_code == 200 and response["Content-Type"] == "audio/wav"
    manifest_out = json.loads((media_root / "manifests" / "mine.json").read_text())
    assert {e["id"] for e in manifest_out["stimuli"]} == {s.id for s in stimuli.values()}
    assert not (media_root / "stimuli" / "manifests").exists()


def test_a_rerun_keeps_everything_and_picks_up_new_attributes(media_root, speech_set, tmp_path, capsys):
    manifest, rows = speech_set
    first = import_(manifest)
    capsys.readouterr()
    again = write_csv(tmp_path / "again.csv", [(str(manifest.parent / n), c, i, v + "!") for n, c, i, v in rows])
    second = import_(again)
    out = capsys.readouterr().out
    assert "0 imported, 6 kept (6 with new attributes), 0 failed; 6 stimuli in 2 items" in out
    assert {k: (s.id, s.checksum) for k, s in second.items()} == {k: (s.id, s.checksum) for k, s in first.items()}
    assert all(s.attributes["voice"].endswith("!") for s in second.values())
    assert Stimulus.objects.count() == 6
    assert sorted(p.name for p in (media_root / "stimuli").iterdir()) == sorted(s.file_name for s in second.values())


def test_a_new_condition_of_an_item_repads_the_item(media_root, speech_set, tmp_path):
    manifest, rows = speech_set
    before = import_(manifest)
    longer = make_speech(tmp_path / "long.wav", SENTENCES["s1"] + " And then some more words.", speed=100)
    extra = write_csv(tmp_path / "extra.csv", [(str(longer), "slowest", "s1", "en-100")])
    after = import_(extra)
    s1 = [s for s in after.values() if s.item == "s1"]
    assert len(s1) == 4 and len({s.size for s in s1}) == 1
    assert s1[0].size > max(s.size for s in before.values() if s.item == "s1")
    for s in s1:
        assert (media_root / "stimuli" / s.file_name).stat().st_size == s.size
        media.check_decodes(media_root / "stimuli" / s.file_name, seconds=100)
    s2 = {k: s.checksum for k, s in after.items() if s.item == "s2"}
    assert s2 == {k: s.checksum for k, s in before.items() if s.item == "s2"}, "other items are left alone"


@pytest.mark.parametrize("suffix", [".mp3", ".ogg", ".opus", ".flac", ".m4a", ".webm"])
def test_each_audio_format_kept_imports_with_its_mime_type(media_root, tmp_path, client, suffix, caplog):
    files = [make_audio(tmp_path / f"{c}{suffix}", seconds, freq) for c, seconds, freq in
             (("a", 0.6, 300), ("b", 1.3, 500))]
    manifest = write_csv(tmp_path / "m.csv", [(f.name, f.stem, "one", "") for f in files])
    with caplog.at_level(logging.WARNING, logger="stimuli"):
        stimuli = list(import_(manifest, "mine", "--keep-audio-format").values())
    assert "encoded size can still be read from its first bytes" in caplog.text
    assert len({s.size for s in stimuli}) == 1
    expected = {".mp3": "audio/mpeg", ".ogg": "audio/ogg", ".opus": "audio/ogg", ".flac": "audio/flac",
                ".m4a": "audio/mp4", ".webm": "audio/webm"}[suffix]
    for s in stimuli:
        r = client.get(f"/m/{s.id}")
        assert r["Content-Type"] == expected and int(r["Content-Length"]) == s.size
        media.check_decodes(media_root / "stimuli" / s.file_name, seconds=100)


@pytest.mark.parametrize("suffix, codec", [(".mp3", "pcm_s16le"), (".opus", "pcm_s16le"), (".m4a", "pcm_s16le"),
                                           (".webm", "pcm_s16le"), (".flac", "pcm_s24le")])
def test_compressed_audio_is_stored_as_pcm_wav_whose_first_bytes_do_not_tell_the_conditions_apart(
        media_root, tmp_path, client, suffix, codec):
    """A compressed file padded to its item's size still states its encoded size in its first bytes (the
    FLAC padding block, the ID3 tag, the Ogg comment page, the MP4 sample table): by default an item's
    audio is stored as PCM WAV, the samples the browser would decode, whose size follows from duration,
    rate and channels. Three conditions of one length whose encoded sizes differ (a tone, noise, silence)
    get files alike up to their samples."""
    extra = {".flac": ["-sample_fmt", "s32", "-bits_per_raw_sample", "24"], ".mp3": ["-q:a", "2"]}.get(suffix, [])
    sources = {"tone": "sine=frequency=440:sample_rate=48000:duration=1",
               "noise": "anoisesrc=color=white:sample_rate=48000:duration=1:seed=7",
               "silence": "anullsrc=r=48000:cl=mono:d=1"}
    paths = {}
    for condition, graph in sources.items():
        paths[condition] = tmp_path / f"{condition}{suffix}"
        ffmpeg("-f", "lavfi", "-i", graph, "-ac", "1", *AUDIO_CODECS[suffix], *extra, paths[condition])
    # the encoded sizes differ (at a constant bit rate, AAC may give two of them one size; the noise was
    # unseeded, and a tone and the noise then came out alike in one run of many)
    assert len({p.stat().st_size for p in paths.values()}) > 1
    manifest = write_csv(tmp_path / "m.csv", [(p.name, c, "one", "") for c, p in paths.items()])
    stimuli = {s.condition: s for s in import_(manifest).values()}
    served = {c: (media_root / "stimuli" / s.file_name).read_bytes() for c, s in stimuli.items()}
    assert {s.file_name.rpartition(".")[2] for s in stimuli.values()} == {"wav"}
    assert len({len(data) for data in served.values()}) == 1 and len(set(served.values())) == 3
    header = {data[:data.index(b"data") + 8] for data in served.values()}   # RIFF, fmt and the data size
    assert len(header) == 1, header
    for c, s in stimuli.items():
        assert client.get(f"/m/{s.id}")["Content-Type"] == "audio/wav"
        stored = media_root / "stimuli" / s.file_name
        assert media.inspect(stored).audio_codec == codec
        # the samples are the source's as ffmpeg decodes them (exactly, for 24-bit FLAC)
        fmt = "s24le" if codec == "pcm_s24le" else "s16le"
        assert decoded(stored, "a", fmt) == decoded(paths[c], "a", fmt)


@pytest.mark.parametrize("suffix, mime", [(".mp4", "video/mp4"), (".webm", "video/webm")])
def test_videos_import_as_video_and_metadata_is_stripped(media_root, tmp_path, client, suffix, mime):
    tagged = make_video(tmp_path / f"jdbn3{suffix}", 1.0, "96x64", "-metadata", "title=jdbn3 condition",
                        "-metadata", "comment=made by model jdbn3")
    plain = make_video(tmp_path / f"orig{suffix}", 1.5, "96x64")
    manifest = write_csv(tmp_path / "m.csv", [(tagged.name, "jdbn3", "u1", ""), (plain.name, "original", "u1", "")])
    assert "jdbn3" in json.dumps(media.ffprobe(tagged)["format"].get("tags", {}))
    stimuli = list(import_(manifest).values())
    assert {s.media_kind for s in stimuli} == {"video"} and len({s.size for s in stimuli}) == 1
    for s in stimuli:
        served = media_root / "stimuli" / s.file_name
        assert media.blind_leaks(served) == [] and "jdbn3" not in served.read_bytes().decode("latin-1")
        assert client.get(f"/m/{s.id}")["Content-Type"] == mime
    [s] = [s for s in stimuli if s.condition == "jdbn3"]
    assert decoded(media_root / "stimuli" / s.file_name, "v") == decoded(tagged, "v")


def test_a_json_manifest_keeps_typed_attributes(media_root, tmp_path):
    make_audio(tmp_path / "a.flac", 0.5)
    make_audio(tmp_path / "b.flac", 0.7, 600)
    (tmp_path / "m.json").write_text(json.dumps({"stimuli": [
        {"file": "a.flac", "condition": "ref", "item": 7, "snr": 12.5, "tags": ["x"]},
        {"file": "b.flac", "condition": "test", "item": 7, "snr": None},
    ]}, indent=1))
    stimuli = {s.condition: s for s in import_(tmp_path / "m.json").values()}
    assert stimuli["ref"].item == "7" and stimuli["ref"].attributes == {"snr": 12.5, "tags": ["x"]}
    assert stimuli["test"].attributes == {"snr": None}


def errors_of(manifest, *args):
    with pytest.raises(CommandError) as error:
        call_command("import_stimuli", str(manifest), "--set", "bad", *args)
    return str(error.value)


def test_manifest_errors_name_the_line_and_the_field_and_import_nothing(media_root, tmp_path):
    good = make_audio(tmp_path / "good.wav", 0.3)
    (tmp_path / "nocol.csv").write_text("file,item\ngood.wav,s1\n")
    assert "line 1: the header lacks the column(s) condition" in errors_of(tmp_path / "nocol.csv")
    write_csv(tmp_path / "m.csv", [
        (good.name, "A", "s1", ""),          # line 2
        ("", "B", "s1", ""),                 # line 3
        ("missing.wav", "C", "s1", ""),      # line 4
        (good.name, "A", "s1", ""),          # line 5: same item and condition as line 2
        (good.name, "", "s2", ""),           # line 6
    ])
    message = errors_of(tmp_path / "m.csv")
    assert "line 3, field file: empty" in message
    assert f"line 4, field file: {tmp_path / 'missing.wav'}: no such file" in message
    assert "line 5: item 's1' already has condition 'A' (line 2)" in message
    assert "line 6, field condition: empty" in message
    assert not StimulusSet.objects.filter(name="bad").exists() and not (media_root / "stimuli").exists()
    (tmp_path / "m.json").write_text('[\n {"file": "good.wav", "condition": "A", "item": "s1"},\n {"file": 3,}\n]')
    assert "line 3 column 13: Expecting property name" in errors_of(tmp_path / "m.json")
    (tmp_path / "m.json").write_text('[\n {"file": "good.wav", "condition": "A", "item": "s1"},\n\n'
                                     ' {"file": "good.wav", "condition": ["B"], "item": "s1"}\n]')
    assert 'line 4, field condition: must be a string, not ["B"]' in errors_of(tmp_path / "m.json")
    (tmp_path / "m.txt").write_text("x")
    assert "a manifest is a .csv or .json file" in errors_of(tmp_path / "m.txt")
    assert "no such file" in errors_of(tmp_path / "nothing.csv")


def test_bad_files_are_named_with_their_reason_and_the_good_ones_imported(media_root, tmp_path):
    good = make_audio(tmp_path / "good.wav", 0.5)
    (tmp_path / "garbage.wav").write_bytes(b"RIFF" + os.urandom(2000))
    truncated = make_audio(tmp_path / "cut.mp3", 2.0)
    truncated.write_bytes(truncated.read_bytes()[:600])
    video_in_audio_item = make_video(tmp_path / "v.mp4", 0.5)
    wide = make_audio(tmp_path / "wide.wav", 0.5, 440, "-c:a", "pcm_s32le")
    write_csv(tmp_path / "m.csv", [
        (good.name, "A", "s1", ""),                  # line 2
        ("garbage.wav", "B", "s1", ""),              # line 3
        (video_in_audio_item.name, "C", "s3", ""),   # line 4
        (wide.name, "D", "s1", ""),                  # line 5
        (truncated.name, "A", "s2", ""),             # line 6
        (good.name, "D", "s3", ""),                  # line 7
    ])
    message = errors_of(tmp_path / "m.csv")
    assert "line 3 (garbage.wav)" in message and "not a readable media file" in message
    assert "line 4 (v.mp4): item 's3' mixes audio and video stimuli" in message
    assert "line 7 (good.wav): item 's3' mixes audio and video stimuli" in message
    assert ("line 5 (wide.wav)" in message and "audio codec pcm_s32le is not one browsers play in wav" in message
            and "--transcode re-encodes it" in message)
    assert "line 6 (cut.mp3)" in message and "does not decode" in message
    assert list(Stimulus.objects.filter(stimulus_set__name="bad").values_list("condition", "item")) == [("A", "s1")]
    leftovers = [p.name for folder in (media_root / "stimuli", media_root / "masters") for p in folder.iterdir()
                 if "partial" in p.name]
    assert leftovers == []
    # --transcode re-encodes the 32-bit wav into what the item's other file is (PCM wav; 24-bit, the most
    # browsers play, for a source of more than 16 bits).
    with pytest.raises(CommandError):
        call_command("import_stimuli", str(tmp_path / "m.csv"), "--set", "bad", "--transcode")
    rows = {s.condition: s for s in Stimulus.objects.filter(stimulus_set__name="bad")}
    assert sorted(rows) == ["A", "D"] and rows["D"].file_name.endswith(".wav")
    assert media.inspect(media_root / "stimuli" / rows["D"].file_name).audio_codec == "pcm_s24le"
    assert rows["A"].size == rows["D"].size


def test_an_import_that_stores_nothing_leaves_no_empty_set_behind(media_root, tmp_path, capsys):
    """A set the run would have made, into which no file could be imported, is not created: a study form
    would offer an empty set. One that already holds stimuli is never removed."""
    (tmp_path / "garbage.wav").write_bytes(b"RIFF" + os.urandom(2000))
    write_csv(tmp_path / "m.csv", [("garbage.wav", "A", "s1", "")])
    assert "line 2 (garbage.wav)" in errors_of(tmp_path / "m.csv")
    assert "nothing imported, 1 failed; the set was not created" in capsys.readouterr().out
    assert not StimulusSet.objects.filter(name="bad").exists()
    assert not (media_root / "manifests" / "bad.json").exists()
    good = make_audio(tmp_path / "good.wav", 0.5)
    write_csv(tmp_path / "ok.csv", [(good.name, "A", "s1", "")])
    call_command("import_stimuli", str(tmp_path / "ok.csv"), "--set", "bad")
    assert StimulusSet.objects.get(name="bad").stimuli.count() == 1
    errors_of(tmp_path / "m.csv")   # the same bad file again, into the set that now holds one
    assert StimulusSet.objects.get(name="bad").stimuli.count() == 1


def test_an_item_mixing_formats_is_refused_or_transcoded_to_one(media_root, tmp_path):
    a, b = make_audio(tmp_path / "a.ogg", 0.5), make_audio(tmp_path / "b.mp3", 0.5)
    write_csv(tmp_path / "m.csv", [(a.name, "A", "s1", ""), (b.name, "B", "s1", "")])
    message = errors_of(tmp_path / "m.csv", "--keep-audio-format")
    assert "line 2 (a.ogg): item 's1' mixes file formats (ogg here, wav for its other files)" in message
    assert "line 3 (b.mp3): item 's1' mixes file formats (mp3 here, wav" in message
    assert not Stimulus.objects.exists()
    call_command("import_stimuli", str(tmp_path / "m.csv"), "--set", "bad", "--transcode", "--keep-audio-format")
    rows = list(Stimulus.objects.all())
    assert {r.file_name.rpartition(".")[2] for r in rows} == {"wav"} and len({r.size for r in rows}) == 1
    # without --keep-audio-format, playable compressed audio goes to PCM wav with no --transcode
    call_command("import_stimuli", str(tmp_path / "m.csv"), "--set", "good")
    rows = list(Stimulus.objects.filter(stimulus_set__name="good"))
    assert {r.file_name.rpartition(".")[2] for r in rows} == {"wav"} and len({r.size for r in rows}) == 1


def test_a_changed_source_under_the_same_item_and_condition_is_refused(media_root, tmp_path):
    a = make_audio(tmp_path / "a.wav", 0.5)
    write_csv(tmp_path / "m.csv", [(a.name, "A", "s1", "")])
    first = import_(tmp_path / "m.csv", "bad")
    make_audio(a, 0.8)
    assert "was imported from a different file" in errors_of(tmp_path / "m.csv")
    assert {k: s.checksum for k, s in import_kept(first)} == {k: s.checksum for k, s in first.items()}


def test_a_set_with_raters_on_it_takes_no_new_stimuli_but_keeps_and_repairs_its_own(media_root, speech_set, tmp_path):
    # Raters admitted later would otherwise be shown the new item, and the item's files re-padded, under a
    # study whose design hash says nothing changed.
    from evalsite.studies.assignment import admit
    from tests.studies.factories import make_study

    manifest, rows = speech_set
    import_(manifest)
    study = make_study(StimulusSet.objects.get(name="mine"), kind="rating", slug="voices", practice=0)
    new = make_speech(tmp_path / "new.wav", SENTENCES["s1"] + " More words.", speed=100)
    extra = write_csv(tmp_path / "extra.csv", [(str(new), "slowest", "s1", "en-100")])
    import_(extra)  # no raters yet: the study's design can still change
    assert Stimulus.objects.filter(stimulus_set__name="mine").count() == len(rows) + 1
    admit(study, "prolific:p1")
    files = {p: p.read_bytes() for p in (media_root / "stimuli").rglob("*") if p.is_file()}
    newer = write_csv(tmp_path / "newer.csv", [(str(new), "slowest", "s2", "en-100")])
    with pytest.raises(CommandError, match=r"line 2 .*item 's2' condition 'slowest' is new, but study voices "
                                           r"already has raters on set 'mine'"):
        import_(newer)
    assert Stimulus.objects.filter(stimulus_set__name="mine").count() == len(rows) + 1
    assert {p: p.read_bytes() for p in (media_root / "stimuli").rglob("*") if p.is_file()} == files
    checksums = dict(Stimulus.objects.filter(stimulus_set__name="mine").values_list("key", "checksum"))
    assert {k: s.checksum for k, s in import_(manifest).items()} == checksums  # its own files: kept as they are


def import_kept(first):
    return [(s.key, s) for s in Stimulus.objects.filter(pk__in=[s.pk for s in first.values()])]


def test_a_set_built_by_regenerate_stimuli_is_not_imported_into(media_root, tmp_path):
    StimulusSet.objects.create(name="demo", design="demo", corpus_id="c", seed=1)
    a = make_audio(tmp_path / "a.wav", 0.5)
    write_csv(tmp_path / "m.csv", [(a.name, "A", "s1", "")])
    with pytest.raises(CommandError, match="was built by regenerate_stimuli"):
        call_command("import_stimuli", str(tmp_path / "m.csv"), "--set", "demo")


def database_url(db):
    if db["ENGINE"].endswith("sqlite3"):
        return f"sqlite:///{db['NAME']}"
    from urllib.parse import quote

    auth = quote(db["USER"] or "") + (":" + quote(db["PASSWORD"]) if db["PASSWORD"] else "")
    return f"postgres://{auth}@{db['HOST'] or 'localhost'}:{db['PORT'] or 5432}/{db['NAME']}"


@pytest.mark.slow
@pytest.mark.django_db(transaction=True)
def test_a_killed_import_resumes_without_duplicates_or_leftovers(tmp_path):
    from django.db import connection

    rows = []
    for i in range(8):
        path = make_audio(tmp_path / f"f{i}.flac", 3.0 + i / 4, 200 + 50 * i)
        rows.append((path.name, f"c{i % 4}", f"s{i // 4}", str(i)))
    manifest = write_csv(tmp_path / "m.csv", rows)
    media_root = tmp_path / "media"
    env = {**os.environ, "VPL_VAR": str(tmp_path / "var"), "MEDIA_ROOT": str(media_root),
           "DATABASE_URL": database_url(connection.settings_dict), "VPL_ALLOW_INSECURE_KEY": "1",
           "DJANGO_SETTINGS_MODULE": "evalsite.settings"}
    cmd = [sys.executable, "manage.py", "import_stimuli", str(manifest), "--set", "killed"]
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, start_new_session=True, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    deadline = time.monotonic() + 240
    while not Stimulus.objects.filter(stimulus_set__name="killed").exists():
        assert proc.poll() is None, proc.stdout.read()
        assert time.monotonic() < deadline
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    at_kill = {s.key: (s.id, s.source_checksum) for s in Stimulus.objects.filter(stimulus_set__name="killed")}
    assert 1 <= len(at_kill) < 8, "the kill must land mid-import"
    done = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert f"{8 - len(at_kill)} imported, {len(at_kill)} kept" in done.stdout
    final = list(Stimulus.objects.filter(stimulus_set__name="killed"))
    assert len(final) == 8 and len({s.key for s in final}) == 8
    assert all({s.key: (s.id, s.source_checksum) for s in final}[k] == v for k, v in at_kill.items())
    served = sorted(p.name for p in (media_root / "stimuli").iterdir())
    assert served == sorted(s.file_name for s in final), "no partial or orphan file is left"
    assert sorted(p.name for p in (media_root / "masters").iterdir()) == served
    for item in ("s0", "s1"):
        assert len({(media_root / "stimuli" / s.file_name).stat().st_size for s in final if s.item == item}) == 1
    for s in final:
        assert sha256(media_root / "stimuli" / s.file_name) == s.checksum


def test_a_rerun_pads_an_item_a_killed_run_registered_but_did_not_pad(media_root, speech_set):
    from stimuli.register import _publish_served, masters_root

    manifest, _ = speech_set
    stimuli = import_(manifest)
    victim = next(s for s in stimuli.values() if s.item == "s1")
    # As a run killed between registering the item's files and padding it leaves them: each its own size.
    data = (masters_root() / victim.file_name).read_bytes()
    from stimuli.padding import pad

    alone = pad(data, "wav", ((len(data) + 16 + 1023) // 1024) * 1024)
    _publish_served(victim.file_name, alone)
    Stimulus.objects.filter(pk=victim.pk).update(size=len(alone), checksum=hashlib.sha256(alone).hexdigest())
    assert len({s.size for s in Stimulus.objects.filter(item="s1")}) == 2
    after = import_(manifest)
    assert len({s.size for s in after.values() if s.item == "s1"}) == 1
    assert after[victim.key].checksum == stimuli[victim.key].checksum


def test_nan_in_a_json_manifest_is_a_manifest_error(media_root, tmp_path):
    make_audio(tmp_path / "a.wav", 0.3)
    (tmp_path / "m.json").write_text('[{"file": "a.wav", "condition": "A", "item": "s1", "snr": NaN}]')
    assert "NaN is not a JSON value" in errors_of(tmp_path / "m.json")


def test_transcode_turns_unplayable_video_into_h264_mp4_and_tags_never_survive(media_root, tmp_path):
    from .conftest import ffmpeg

    mkv = tmp_path / "a.mkv"  # H.264 in Matroska: not a container browsers are promised to play
    ffmpeg("-f", "lavfi", "-i", "testsrc=size=96x64:rate=10:duration=0.8", "-c:v", "libx264", "-pix_fmt", "yuv420p",
           "-metadata", "title=jdbn3", mkv)
    full_chroma = tmp_path / "b.mp4"  # 4:4:4 H.264, which Firefox and Safari do not decode
    ffmpeg("-f", "lavfi", "-i", "testsrc=size=96x64:rate=10:duration=1.2", "-c:v", "libx264", "-pix_fmt", "yuv444p",
           full_chroma)
    tagged = make_audio(tmp_path / "c.mp3", 0.5, 440, "-metadata", "title=separate condition",
                        "-metadata", "artist=jdbn3")
    write_csv(tmp_path / "m.csv", [(mkv.name, "jdbn3", "v1", ""), (full_chroma.name, "original", "v1", ""),
                                   (tagged.name, "separate", "a1", "")])
    message = errors_of(tmp_path / "m.csv")
    assert "line 2 (a.mkv)" in message and "the extension .mkv is not one of" in message
    assert "line 3 (b.mp4)" in message and "pixel format yuv444p is not 4:2:0" in message
    call_command("import_stimuli", str(tmp_path / "m.csv"), "--set", "bad", "--transcode")
    rows = {s.condition: s for s in Stimulus.objects.filter(stimulus_set__name="bad")}
    for condition in ("jdbn3", "original"):
        info = media.inspect(media_root / "stimuli" / rows[condition].file_name)
        assert (info.container, info.video_codec, info.playable) == ("mp4", "h264", True)
        assert rows[condition].file_name.endswith(".mp4")
    assert rows["jdbn3"].size == rows["original"].size
    assert rows["separate"].file_name.endswith(".wav")  # playable compressed audio: decoded to PCM
    for row in rows.values():
        served = media_root / "stimuli" / row.file_name
        assert media.blind_leaks(served) == []
        assert b"jdbn3" not in served.read_bytes() and b"separate" not in served.read_bytes()


def test_manifest_values_no_database_stores_are_refused_naming_line_and_field(media_root, tmp_path):
    """Red-team findings, each once a traceback (and a 500 on the upload page): JSON nested a thousand
    deep (RecursionError), a number that overflows to infinity (the JSON column's check), a NUL character
    (PostgreSQL's text and jsonb; SQLite kept it silently); and a CSV field over the csv module's limit
    was reported one line early. Nothing is imported."""
    make_audio(tmp_path / "a.wav", 0.3)
    make_audio(tmp_path / "b.wav", 0.3, 600)
    (tmp_path / "deep.json").write_text("[" * 1000 + "]" * 1000)
    assert "nested too deeply" in errors_of(tmp_path / "deep.json")
    (tmp_path / "nested.json").write_text(json.dumps([
        {"file": "a.wav", "condition": "A", "item": "s1", "x": json.loads("[" * 30 + "]" * 30)}]))
    assert "line 1, field x: nested more than 20 levels" in errors_of(tmp_path / "nested.json")
    (tmp_path / "big.json").write_text('[\n{"file": "a.wav", "condition": "A", "item": "s1", "loud": 1e400},\n'
                                       '{"file": "b.wav", "condition": "B", "item": "s1", "x": {"y": [-1e999]}}\n]')
    message = errors_of(tmp_path / "big.json")
    assert "line 2, field loud: inf is not a finite number" in message
    assert "line 3, field x: -inf is not a finite number" in message
    (tmp_path / "nul.csv").write_text("file,condition,item,note\na.wav,A,s1,ok\nb.wav,B,s1,a\x00b\n")
    assert "line 3, field note: contains a NUL character" in errors_of(tmp_path / "nul.csv")
    (tmp_path / "nul.json").write_text(json.dumps([{"file": "a.wav", "condition": "A\u0000", "item": "s1"}]))
    assert "line 1, field condition: contains a NUL character" in errors_of(tmp_path / "nul.json")
    (tmp_path / "wide.csv").write_text("file,condition,item,note\na.wav,A,s1,ok\nb.wav,B,s1," + "x" * 200_000 + "\n")
    assert "line 3: field larger than field limit" in errors_of(tmp_path / "wide.csv")
    (tmp_path / "zw.csv").write_text("file,condition,item\na.wav,A,s1\nb.wav,A\u200b,s1\n", encoding="utf-8")
    assert "line 3, field condition: contains the invisible character U+200B" in errors_of(tmp_path / "zw.csv")
    assert not Stimulus.objects.exists()
