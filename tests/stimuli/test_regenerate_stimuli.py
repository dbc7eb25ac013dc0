"""regenerate_stimuli as a subprocess on a tiny design: killed mid-run, resumed, repaired, and blind."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from urllib.parse import quote

import pytest
from django.db import connection

from stimuli.plan import CONDITIONS
from stimuli.models import Stimulus, StimulusSet
from synthesis.features.cache import file_digest

from .conftest import mp4_head

# The mark makes pytest-django create the test database; the build itself commits from a subprocess.
pytestmark = [pytest.mark.slow, pytest.mark.django_db]
ROOT = Path(__file__).resolve().parents[2]
SET = "tiny"
# 2 speakers (the tiny corpus has one female, one male) x 1 sentence x 2 conditions, + 2 mismatched.
TINY = ["--design", "demo", "--set", SET, "--speakers", "2", "--any-gender", "--emotions", "any",
        "--per-emotion", "1", "--conditions", "original,jdbn3", "--size", "160x120", "--fps", "10",
        "--em-iterations", "3", "--seed", "5"]
TOTAL = 6


def database_url(db):
    """The URL of the test database this process uses, so the command writes where the test reads."""
    if db["ENGINE"].endswith("sqlite3"):
        return f"sqlite:///{db['NAME']}"
    auth = quote(db["USER"] or "") + (":" + quote(db["PASSWORD"]) if db["PASSWORD"] else "")
    return f"postgres://{auth}@{db['HOST'] or 'localhost'}:{db['PORT'] or 5432}/{db['NAME']}"


class Build:
    def __init__(self, corpus, var):
        self.media = var / "media"
        self.videos = self.media / "stimuli"
        self.env = {**os.environ, "VPL_VAR": str(var), "MEDIA_ROOT": str(self.media),
                    "DATABASE_URL": database_url(connection.settings_dict), "VPL_ALLOW_INSECURE_KEY": "1",
                    "DJANGO_SETTINGS_MODULE": "evalsite.settings", "PYOPENGL_PLATFORM": "egl"}
        self.cmd = [sys.executable, "manage.py", "regenerate_stimuli", "--corpus", str(corpus), *TINY]

    def start(self, *extra):
        return subprocess.Popen([*self.cmd, *extra], cwd=ROOT, env=self.env, start_new_session=True,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)

    def run(self, *extra, ok=True):
        done = subprocess.run([*self.cmd, *extra], cwd=ROOT, env=self.env, capture_output=True, text=True,
                              timeout=300)
        assert (done.returncode == 0) == ok, done.stdout + done.stderr
        return done.stdout + done.stderr

    def rows(self):
        return {s.key: s for s in Stimulus.objects.filter(stimulus_set__name=SET)}


def kill_after_first_video(build):
    """Start a 2-process build and kill its whole process group once one video is registered."""
    proc = build.start("--jobs", "2")
    deadline = time.monotonic() + 240
    while not build.rows():
        assert proc.poll() is None, f"build ended before any video was registered:\n{proc.stdout.read()}"
        assert time.monotonic() < deadline, "no video registered within 240 s"
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    return build.rows()


@pytest.fixture(scope="module")
def story(tiny_corpus, tmp_path_factory, django_db_setup, django_db_blocker):
    """Kill, resume, rerun with --only-missing, damage two files and repair them on a two-worker Dask
    cluster, try another seed under the same set name; record what was seen."""
    from distributed import LocalCluster

    seen = {}
    with django_db_blocker.unblock():
        build = Build(tiny_corpus, tmp_path_factory.mktemp("var"))
        seen["build"] = build
        seen["at_kill"] = kill_after_first_video(build)
        seen["resume_out"] = build.run("--jobs", "1")
        seen["resumed"] = build.rows()
        seen["noop_out"] = build.run("--only-missing")
        seen["after_noop"] = build.rows()
        damaged, deleted = sorted(seen["after_noop"].values(), key=lambda s: s.key)[:2]
        with open(build.videos / damaged.file_name, "ab") as f:
            f.write(b"\0")
        (build.videos / deleted.file_name).unlink()
        seen["damaged"] = {damaged.key, deleted.key}
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
            seen["repair_out"] = build.run("--only-missing", "--dask", cluster.scheduler_address)
        seen["repaired"] = build.rows()
        seen["conflict_out"] = build.run("--only-missing", "--seed", "6", ok=False)
        yield seen
        Stimulus.objects.filter(stimulus_set__name=SET).delete()
        StimulusSet.objects.filter(name=SET).delete()


def assert_intact(build, rows):
    assert len(rows) == TOTAL
    for row in rows.values():
        assert row.file_name == f"{row.id}.mp4"
        assert file_digest(build.videos / row.file_name) == row.checksum, row.key
    assert not list(build.videos.glob(".*partial*"))


def check_killed_build_resumes_without_redoing_finished_videos(story):
    at_kill, resumed = story["at_kill"], story["resumed"]
    assert 1 <= len(at_kill) < TOTAL, "the kill must land mid-run"
    assert_intact(story["build"], resumed)
    for key, row in at_kill.items():
        # not redone: same id, render time and rendered content; the served file's checksum may change when
        # the resumed run completes the item and every file of it is padded to the item's new size
        assert (resumed[key].id, resumed[key].source_checksum, resumed[key].rendered) == \
            (row.id, row.source_checksum, row.rendered)
    assert f"{TOTAL - len(at_kill)} rendered, {len(at_kill)} kept" in story["resume_out"]


def check_only_missing_keeps_verified_videos_and_rerenders_damaged_ones_identically_on_dask(story):
    resumed, after_noop, repaired = story["resumed"], story["after_noop"], story["repaired"]
    assert "0 rendered" in story["noop_out"]
    assert {k: (r.id, r.rendered) for k, r in after_noop.items()} == {k: (r.id, r.rendered) for k, r in resumed.items()}
    assert "2 rendered" in story["repair_out"]
    assert_intact(story["build"], repaired)
    assert {k: r.id for k, r in repaired.items()} == {k: r.id for k, r in resumed.items()}
    redone = {k for k in repaired if repaired[k].rendered != resumed[k].rendered}
    assert redone == story["damaged"]
    # Rendering is deterministic: the Dask workers remake the very bytes the local pool made.
    assert {k: r.checksum for k, r in repaired.items()} == {k: r.checksum for k, r in resumed.items()}


def check_another_seed_under_the_same_set_name_is_refused(story):
    assert "choose another --set name" in story["conflict_out"]
    assert len(story["repaired"]) == TOTAL


def check_design_is_complete_and_mismatched_rows_name_the_other_speaker(story):
    rows = list(story["repaired"].values())
    speakers = sorted({r.speaker for r in rows})
    assert len(speakers) == 2
    matched = [r for r in rows if not r.mismatched]
    assert sorted((r.speaker, r.condition) for r in matched) == sorted(
        (s, c) for s in speakers for c in ("original", "jdbn3"))
    crossed = [r for r in rows if r.mismatched]
    assert sorted((r.speaker, r.training_speaker) for r in crossed) == [(speakers[0], speakers[1]),
                                                                        (speakers[1], speakers[0])]
    assert all(r.condition == "jdbn3" and r.model_checksum for r in crossed)
    assert all(r.model_checksum == "" for r in matched if r.condition != "jdbn3")
    assert all(r.duration > 0.5 and r.seed == 5 for r in rows)


def probe(path):
    out = subprocess.run(["ffprobe", "-v", "error", "-show_format", "-show_streams", "-of", "json", str(path)],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def probe_text(path):
    info = probe(path)
    tags = [info["format"].get("tags", {})] + [s.get("tags", {}) for s in info["streams"]]
    return " ".join(f"{k}={v}" for t in tags for k, v in t.items()).lower() + " " + info["format"]["filename"].lower()


def check_no_file_name_or_media_metadata_names_a_condition(story):
    build, rows = story["build"], story["repaired"]
    served = sorted(p.name for p in build.videos.iterdir())
    assert served == sorted(r.file_name for r in rows.values())
    for name in served:
        text = probe_text(build.videos / name)
        assert not [c for c in CONDITIONS if c in text], text
        assert "jdbn" not in text and "separate" not in text


def check_manifest_and_fap_files_stay_out_of_the_served_folder(story):
    build, rows = story["build"], story["repaired"]
    manifest = json.loads((build.media / "manifests" / f"{SET}.json").read_text())
    assert not (build.videos / "manifests").exists()
    assert manifest["corpus"]["synthetic"] is True and manifest["corpus"]["label"].startswith("synthetic")
    by_id = {s["id"]: s for s in manifest["stimuli"]}
    assert set(by_id) == {r.id for r in rows.values()}
    for row in rows.values():
        entry = by_id[row.id]
        assert (entry["condition"], entry["sha256"], entry["training_speaker"]) == (
            row.condition, row.checksum, row.training_speaker)
        version, name, fps, frames = (build.media / "fap" / SET / f"{row.id}.fap").read_text().split()[:4]
        [video] = [s for s in probe(build.videos / row.file_name)["streams"] if s["codec_type"] == "video"]
        assert (version, name, float(fps), int(frames)) == ("2.1", row.id, 10.0, int(video["nb_frames"]))
    assert {m["sha256"] for m in manifest["models"]} == {r.model_checksum for r in rows.values() if r.model_checksum}


def check_each_sentence_s_videos_have_one_size_and_identical_headers(story):
    """#13 items 1-2: within a sentence (the item) every video has one byte size, and /m/<id> answers
    with the same headers for each of them apart from the ETag (the content's sha256)."""
    from django.test import Client, override_settings

    build, rows = story["build"], story["repaired"]
    by_item = {}
    for row in rows.values():
        assert row.item == row.sentence
        by_item.setdefault(row.item, []).append(row)
    assert all(len(group) >= 2 for group in by_item.values())
    manifest = json.loads((build.media / "manifests" / f"{SET}.json").read_text())
    assert manifest["render_order_seed"] == 5
    client = Client()
    with override_settings(STIMULI_ROOT=build.videos):
        for group in by_item.values():
            sizes = {(build.videos / r.file_name).stat().st_size for r in group}
            assert len(sizes) == 1 and sizes == {r.size for r in group}
            seen = []
            for r in group:
                response = client.get(f"/m/{r.id}", headers={"range": "bytes=0-99"})
                headers = dict(response.headers)
                assert headers.pop("ETag") == f'"{r.checksum}"' and "Last-Modified" not in headers
                seen.append(headers)
            assert all(h == seen[0] for h in seen)
            # Nor the encoded sizes: one moov (sample sizes, offsets, btrt) and one mdat size for the item,
            # so ffprobe reports each file alike; a rater once ranked conditions by the mdat header's size.
            heads = {mp4_head((build.videos / r.file_name).read_bytes()) for r in group}
            assert len(heads) == 1, [r.condition for r in group]
            probes = [probe(build.videos / r.file_name) for r in group]
            for info in probes:
                info["format"].pop("filename")
            assert all(info == probes[0] for info in probes)
    for row in rows.values():
        assert probe(build.videos / row.file_name)["format"]["duration"]  # padded, still a readable mp4


def test_a_killed_build_resumes_and_stays_complete_repairable_and_blind(story):
    """One build story checked step by step: a single test, so parallel workers never build it twice."""
    for check in (
        check_killed_build_resumes_without_redoing_finished_videos,
        check_only_missing_keeps_verified_videos_and_rerenders_damaged_ones_identically_on_dask,
        check_another_seed_under_the_same_set_name_is_refused,
        check_design_is_complete_and_mismatched_rows_name_the_other_speaker,
        check_no_file_name_or_media_metadata_names_a_condition,
        check_manifest_and_fap_files_stay_out_of_the_served_folder,
        check_each_sentence_s_videos_have_one_size_and_identical_headers,
    ):
        check(story)


@pytest.mark.parametrize("args, message", [
    (["--corpus", "/nonexistent/corpus"], "/nonexistent/corpus: corpus folder does not exist"),
    (["--size", "641x480"], "--size even"),
    (["--size", "big"], "--size must look like 640x480"),
    (["--conditions", "original,shaky"], "unknown conditions ['shaky']"),
    (["--speakers", "3"], "needs 3 speakers of gender F; corpus has 1"),
])
def test_bad_arguments_get_a_clear_error(tiny_corpus, args, message):
    from django.core.management import CommandError, call_command

    with pytest.raises(CommandError) as error:
        call_command("regenerate_stimuli", "--design", "demo", "--corpus", str(tiny_corpus), *args)
    assert message in str(error.value)
